#version 330 core
// Presenter: draws one pipeline buffer into a rectangle of a window's framebuffer, mapped
// for the eye the way inspector/results/pictures.py maps it on the CPU (the PNG files), so
// that the viewport and the saved pictures show the same colours. The GPU values are never
// changed. Texels are fetched exactly (nearest, no filtering): a pixel of the picture is a
// texel.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D value_buffer;     // the buffer shown (float or normalised; depth too)
uniform isampler2D id_buffer;       // the material buffer, when it is the one shown
uniform sampler2D position_buffer;  // foreground mask: eye-space z != 0
uniform sampler2D color_table;      // (N, 1) RGB colour map for depth, N >= 2
uniform sampler2D palette;          // (MAX_MATERIALS, 1) RGB, one colour per material id
uniform bool has_mask;
uniform ivec4 target;               // x, y, width, height of the picture, window pixels
uniform ivec2 buffer_size;
uniform vec3 range_low;             // position: per-channel range; depth: x = window depth
uniform vec3 range_high;
uniform vec3 background;            // uncovered pixels of position, normal, depth
uniform float constant_value;       // PRESENT_CONSTANT: an inactive buffer's neutral value

out vec4 color;

vec3 unit_range(vec3 v) {
    vec3 span = range_high - range_low;
    return vec3(span.x > 0.0 ? (v.x - range_low.x) / span.x : 0.5,
                span.y > 0.0 ? (v.y - range_low.y) / span.y : 0.5,
                span.z > 0.0 ? (v.z - range_low.z) / span.z : 0.5);
}

vec3 color_map(float t) {
    int n = textureSize(color_table, 0).x;
    float u = clamp(t, 0.0, 1.0) * float(n - 1);
    int i = min(int(floor(u)), n - 2);
    float f = u - float(i);
    return mix(texelFetch(color_table, ivec2(i, 0), 0).rgb,
               texelFetch(color_table, ivec2(i + 1, 0), 0).rgb, f);
}

void main() {
    vec2 local = (gl_FragCoord.xy - vec2(target.xy)) * vec2(buffer_size) / vec2(target.zw);
    ivec2 texel = clamp(ivec2(floor(local)), ivec2(0), buffer_size - 1);
    vec3 rgb;
    // PRESENT_MODE is a define (one program per mapping): llvmpipe runs every branch of a
    // run-time `if` on a uniform, so a mapping not shown must not be compiled at all.
#if PRESENT_MODE == PRESENT_CONSTANT
    rgb = vec3(constant_value);
#elif PRESENT_MODE == PRESENT_MATERIAL
    int id = texelFetch(id_buffer, texel, 0).r;
    rgb = texelFetch(palette, ivec2(clamp(id, 0, MAX_MATERIALS - 1), 0), 0).rgb;
#else
    vec4 value = texelFetch(value_buffer, texel, 0);
#if PRESENT_MODE == PRESENT_COLOR
    rgb = value.rgb;
#elif PRESENT_MODE == PRESENT_GRAY
    rgb = vec3(value.r);
#else
    bool covered = !has_mask || texelFetch(position_buffer, texel, 0).z != 0.0;
#if PRESENT_MODE == PRESENT_NORMAL
    rgb = covered ? value.xyz * 0.5 + 0.5 : background;
#elif PRESENT_MODE == PRESENT_POSITION
    rgb = covered ? unit_range(value.xyz) : background;
#else  // PRESENT_DEPTH: window depth (affine in 1 / distance) over its range, near bright
    float span = range_high.x - range_low.x;
    float t = span > 0.0 ? (value.r - range_low.x) / span : 0.5;
    rgb = covered ? color_map(1.0 - t) : background;
#endif
#endif
#endif
    color = vec4(clamp(rgb, 0.0, 1.0), 1.0);
}

#endif
