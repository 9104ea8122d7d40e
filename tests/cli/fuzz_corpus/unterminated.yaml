name: "unterminated
robots: [1, 2
