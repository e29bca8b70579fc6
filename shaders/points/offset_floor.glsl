#version 330 core
// The fetch baseline of the passes that read one eye z per sample of a point set (the
// hemisphere's rays, the kernel's offsets), for the bench: per pixel the same texel fetches as
// shaders/hemisphere/hemisphere.glsl and shaders/kernel/kernel.glsl (own position and normal,
// then one eye-z fetch per sample, four with INTERPOLATE), at pixel offsets like the samples'
// typical ones, each with one compare and one accumulate, and no other work. A pass's time over
// this one's says how close it is to the cost of its memory reads alone.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;
uniform sampler2D normal_buffer;
uniform sampler2D view_z_buffer;
uniform ivec2 offsets[OFFSET_COUNT];  // each sample's typical pixel offset

out float floor_value;

#include "floor_fetches.glsl"

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(view_z_buffer, 0) - 1;
    float pz = texelFetch(position_buffer, texel, 0).z;
    if (pz == 0.0) {
        floor_value = 1.0;
        return;
    }
    float acc = texelFetch(normal_buffer, texel, 0).x;
    // OFFSET_FETCHES (gl/techniques/hemisphere/passes.py): FETCH(i) for i = 0 .. OFFSET_COUNT - 1,
    // written out as the passes write out their samples (no loop)
#define FETCH(i) acc += fetches(texel + offsets[i], last, pz);
    OFFSET_FETCHES
#undef FETCH
    floor_value = acc;
}

#endif
