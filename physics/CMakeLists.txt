# physics/: filled by a later change
