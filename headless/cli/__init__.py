"""The headless commands' shared skeleton: help layout, --out/engine/SDL set-up, exit statuses."""
