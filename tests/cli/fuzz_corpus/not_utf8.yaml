name: ÿþý
robots: 2
