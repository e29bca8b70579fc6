#version 330 core
// The CS5625 framework's g-buffer layout, from the pipeline's g-buffer, for a user's shader
// in the assignment's contract (gl/user/shader.py): DiffuseBuffer = (diffuse rgb, e.x),
// PositionBuffer = (eye-space position, e.y), where e is the framework's encoding of the unit
// eye-space normal, e = normalize(n.xy) sqrt(0.5 n.z + 0.5). Along +-z exactly the encoding
// has no value (normalize of a zero vector): its limit e = (sqrt(0.5 n.z + 0.5), 0) is
// written (gl/user/shader.py: encode_normals, its CPU twin). The background is 0 in both.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;
uniform sampler2D normal_buffer;
uniform sampler2D diffuse_buffer;

layout(location = 0) out vec4 framework_diffuse;
layout(location = 1) out vec4 framework_position;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec3 p = texelFetch(position_buffer, texel, 0).xyz;
    if (p.z == 0.0) {
        framework_diffuse = vec4(0.0);
        framework_position = vec4(0.0);
        return;
    }
    vec3 n = texelFetch(normal_buffer, texel, 0).xyz;
    float len_xy = length(n.xy);
    vec2 e = (len_xy > 0.0 ? n.xy / len_xy : vec2(1.0, 0.0)) * sqrt(max(0.5 * n.z + 0.5, 0.0));
    framework_diffuse = vec4(texelFetch(diffuse_buffer, texel, 0).rgb, e.x);
    framework_position = vec4(p, e.y);
}

#endif
