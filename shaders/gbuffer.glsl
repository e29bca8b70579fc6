#version 330 core
// G-buffer (material properties) pass: one multiple-render-target write per fragment.
// Vertices are float32 relative to their object's centre and stay on the GPU; per object,
// `object_to_eye` (composed in float64 on the CPU, so far-away scenes keep their
// precision) takes them to eye space, and the material's id and diffuse colour are
// uniforms (constant over an object: no per-vertex copies to fetch and interpolate).
// Face culling is set per object by the pass: a single-sided plane seen from below keeps
// its +y normal, and SSAO then finds it fully occluded.

#if defined VERTEX_SHADER

uniform mat4 projection;
uniform mat4 object_to_eye;
uniform mat3 normal_matrix;  // the view's rotation: world normals to eye space

in vec3 in_position;
in vec3 in_normal;

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 eye = object_to_eye * vec4(in_position, 1.0);
    v_position = eye.xyz;
    v_normal = normal_matrix * in_normal;
    gl_Position = projection * eye;
}

#elif defined FRAGMENT_SHADER

uniform vec3 diffuse;
uniform int material;

in vec3 v_position;
in vec3 v_normal;

layout(location = 0) out vec4 out_diffuse;
layout(location = 1) out vec4 out_position;  // background stays 0 (the clear value)
layout(location = 2) out vec4 out_normal;
layout(location = 3) out int out_material;
layout(location = 4) out float out_view_z;  // eye-space z alone: what SSAO samples read

void main() {
    out_diffuse = vec4(diffuse, 1.0);
    out_position = vec4(v_position, 1.0);
    // Interpolated normals are shorter than 1; a zero normal (degenerate triangle) stays
    // zero so the SSAO pass can recognise it instead of dividing by zero.
    float len2 = dot(v_normal, v_normal);
    // w: the eye z again, so that one fetch gives the blur both of what it compares
    out_normal = vec4(len2 > 0.0 ? v_normal * inversesqrt(len2) : vec3(0.0), v_position.z);
    out_material = material;
    out_view_z = v_position.z;
}

#endif
