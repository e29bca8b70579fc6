"""The window's models: Qt objects with signals and no widget or GL in them. The state
(what the user chose), the frame feed (the frames rendered, and what they must bring),
the pixel probe, the accuracy model with its reference worker and sweep, the scene loader
and the shader watcher. Views subscribe to them; the viewport renders them."""
