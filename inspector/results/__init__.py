"""What the command line and the window share, with no Qt: bench records, the
references of a frame, a pixel probe, pictures of buffers, plots and files."""
