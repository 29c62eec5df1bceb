# render/: filled by a later change
