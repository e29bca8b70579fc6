#version 330 core
// The view-space depth a user's shader in the engine contract reads as ViewDepth
// (gl/user/shader.py): -z of the eye-space position, positive in front, 0 on the background.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;

out float view_depth;

void main() {
    view_depth = -texelFetch(position_buffer, ivec2(gl_FragCoord.xy), 0).z;
}

#endif
