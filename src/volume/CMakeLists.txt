# volume layer: see docs/architecture.md
