# HOSTILE INPUT: a list, not a mapping
- 1
- 2
