"""CPU twins of the shaders: each computes what its shader computes, in numpy, with the
shader's float32 expressions in the shader's order, so that the two agree to the last bit
(or, where the GPU fuses a multiply and an add, on all but a rare sample whose test is
decided within that rounding). The tests hold each pass to its twin."""
