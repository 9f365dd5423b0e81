# hostile: an empty file
# exit: 2
# run: check
