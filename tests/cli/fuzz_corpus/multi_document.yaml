---
robots: 2
---
robots: 3
