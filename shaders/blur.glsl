#version 330 core
// Depth-aware blur for interleaved SSAO: the mean visibility over the 4x4 window that
// holds one pixel of each ray rotation (offsets -2..1), counting only neighbours on the
// same surface: eye depth within `depth_tolerance` and normals within about 37 degrees.
// Two fetches a tap: the normal buffer's w holds the eye z (shaders/gbuffer.glsl).
// gl/twin/blur.py is the same in numpy.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D visibility_buffer;
uniform sampler2D normal_buffer;  // xyz: unit normal, w: eye z
uniform float depth_tolerance;

out float blurred_visibility;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(normal_buffer, 0) - 1;
    vec4 nz = texelFetch(normal_buffer, texel, 0);
    float z = nz.w;
    vec3 n = nz.xyz;
    float own = texelFetch(visibility_buffer, texel, 0).r;
    if (z == 0.0) {  // background
        blurred_visibility = own;
        return;
    }
    float sum = 0.0;
    float count = 0.0;
#if defined BOX
    for (int dy = -2; dy < 2; ++dy) {
        for (int dx = -2; dx < 2; ++dx) {
            sum += texelFetch(visibility_buffer, clamp(texel + ivec2(dx, dy), ivec2(0), last),
                              0).r;
        }
    }
    blurred_visibility = sum * (1.0 / 16.0);
    return;
#endif
    for (int dy = -2; dy < 2; ++dy) {
        for (int dx = -2; dx < 2; ++dx) {
            ivec2 q = texel + ivec2(dx, dy);
            if (q.x < 0 || q.y < 0 || q.x > last.x || q.y > last.y) continue;
            vec4 q_nz = texelFetch(normal_buffer, q, 0);
            float qz = q_nz.w;
            vec3 qn = q_nz.xyz;
            if (qz == 0.0 || !(abs(qz - z) <= depth_tolerance) || !(dot(n, qn) >= 0.8)) continue;
            sum += texelFetch(visibility_buffer, q, 0).r;
            count += 1.0;
        }
    }
    // the pixel itself always counts unless its normal is unusable; then keep its value
    blurred_visibility = count > 0.0 ? sum / count : own;
}

#endif
