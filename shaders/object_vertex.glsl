// Included by the passes that draw the scene's objects (gbuffer, forward): the vertex
// stage. Vertices are float32 relative to their geometry's centre and stay on the GPU; per
// object, `object_to_eye` (composed in float64 on the CPU, so far-away scenes keep their
// precision) takes them to eye space and `normal_matrix` (the inverse transpose of its
// linear part) takes its normals there.
uniform mat4 projection;
uniform mat4 object_to_eye;
uniform mat3 normal_matrix;
uniform vec2 uv_scale;  // 0.5 along an axis whose texture is mirrored (see geometry.py)

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;  // OpenGL's convention: v = 0 at the image's bottom row
in vec3 in_color;  // linear; white where the file has none
in vec4 in_tangent;  // xyz toward increasing u, w the handedness; zero without a normal map

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out vec3 v_color;
out vec4 v_tangent;  // eye space; w the handedness there (a mirroring object turns it)

void main() {
    vec4 eye = object_to_eye * vec4(in_position, 1.0);
    v_position = eye.xyz;
    v_normal = normal_matrix * in_normal;
    v_uv = in_uv * uv_scale;
    v_color = in_color;
    mat3 linear = mat3(object_to_eye);
    v_tangent = vec4(linear * in_tangent.xyz,
                     determinant(linear) < 0.0 ? -in_tangent.w : in_tangent.w);
    gl_Position = projection * eye;
}
