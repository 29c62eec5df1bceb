# scenes/: filled by a later change
