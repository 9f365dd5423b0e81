# hostile: a list instead of a mapping
# exit: 2
# run: check
- hybridroute: 1
- coordinates: [r]
