%YAML 1.1
%TAG ! tag:x,2000:
---
robots: !x 2
