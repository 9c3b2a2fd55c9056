"""Where a command's files go: staged in a work folder, swapped in whole (folder_swap, staging)."""
