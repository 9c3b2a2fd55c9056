"""One module per headless command (``add_arguments``, ``run``); only mfcr_cli.py names them."""
