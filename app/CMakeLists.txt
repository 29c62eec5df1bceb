# app/: filled by a later change
