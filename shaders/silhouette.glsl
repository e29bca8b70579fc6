#version 330 core
// Silhouette pass (the "silhouette" effect): edge strength in [0, 1] where the material
// id, the normal or the eye-space depth changes between neighbouring pixels.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;
uniform sampler2D normal_buffer;
uniform isampler2D material_buffer;

out float edge;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(position_buffer, 0) - 1;
    int id = texelFetch(material_buffer, texel, 0).r;
    vec3 n = texelFetch(normal_buffer, texel, 0).xyz;
    float z = texelFetch(position_buffer, texel, 0).z;
    float strength = 0.0;
    ivec2 offsets[4] = ivec2[](ivec2(1, 0), ivec2(-1, 0), ivec2(0, 1), ivec2(0, -1));
    for (int i = 0; i < 4; ++i) {
        ivec2 q = clamp(texel + offsets[i], ivec2(0), last);
        int qid = texelFetch(material_buffer, q, 0).r;
        float qz = texelFetch(position_buffer, q, 0).z;
        vec3 qn = texelFetch(normal_buffer, q, 0).xyz;
        if (qid != id) strength = 1.0;
        else if (id != 0) {
            float jump = abs(qz - z) / max(abs(z), 1e-6);
            strength = max(strength, smoothstep(0.01, 0.04, jump));
            strength = max(strength, smoothstep(0.3, 0.6, 1.0 - dot(n, qn)));
        }
    }
    edge = strength;
}

#endif
