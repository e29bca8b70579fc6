#version 330 core
// G-buffer (material properties) pass: eye-space vertices in, one multiple-render-target
// write per fragment. Positions arrive already in eye space (composed in float64 on the
// CPU), so only the projection is applied here. No face culling: a single-sided plane
// seen from below keeps its +y normal, and SSAO then finds it fully occluded.

#if defined VERTEX_SHADER

uniform mat4 projection;

in vec3 in_position;
in vec3 in_normal;
in vec3 in_diffuse;
in int in_material;

out vec3 v_position;
out vec3 v_normal;
out vec3 v_diffuse;
flat out int v_material;

void main() {
    v_position = in_position;
    v_normal = in_normal;
    v_diffuse = in_diffuse;
    v_material = in_material;
    gl_Position = projection * vec4(in_position, 1.0);
}

#elif defined FRAGMENT_SHADER

in vec3 v_position;
in vec3 v_normal;
in vec3 v_diffuse;
flat in int v_material;  // flat: an id is never interpolated

layout(location = 0) out vec4 out_diffuse;
layout(location = 1) out vec4 out_position;  // background stays 0 (the clear value)
layout(location = 2) out vec4 out_normal;
layout(location = 3) out int out_material;
layout(location = 4) out float out_view_z;  // eye-space z alone: what SSAO samples read

void main() {
    out_diffuse = vec4(v_diffuse, 1.0);
    out_position = vec4(v_position, 1.0);
    // Interpolated normals are shorter than 1; a zero normal (degenerate triangle) stays
    // zero so the SSAO pass can recognise it instead of dividing by zero.
    float len2 = dot(v_normal, v_normal);
    // w: the eye z again, so that one fetch gives the blur both of what it compares
    out_normal = vec4(len2 > 0.0 ? v_normal * inversesqrt(len2) : vec3(0.0), v_position.z);
    out_material = v_material;
    out_view_z = v_position.z;
}

#endif
