#version 330 core
// The GTAO pass's fetch floor, for the bench: per pixel the same texel fetches as
// shaders/gtao/gtao.glsl (own eye z and normal, then one eye-z fetch per step and side, four
// with INTERPOLATE), at offsets like the steps', each with one compare and one accumulate,
// and no other work. The GTAO pass's time over this one's says how close it is to the cost
// of its memory reads alone.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D normal_buffer;
uniform sampler2D view_z_buffer;
uniform ivec2 offsets[SLICES * STEPS];  // each step's typical offset on the +d side

out float floor_value;

#include "floor_fetches.glsl"

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(view_z_buffer, 0) - 1;
    float pz = texelFetch(view_z_buffer, texel, 0).r;
    if (pz == 0.0) {
        floor_value = 1.0;
        return;
    }
    float acc = texelFetch(normal_buffer, texel, 0).x;
    for (int i = 0; i < SLICES * STEPS; ++i) {
        acc += fetches(texel - offsets[i], last, pz);
        acc += fetches(texel + offsets[i], last, pz);
    }
    floor_value = acc;
}

#endif
