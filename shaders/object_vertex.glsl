// Included by the passes that draw the scene's objects (gbuffer, forward): the vertex
// stage. Vertices are float32 relative to their object's centre and stay on the GPU; per
// object, `object_to_eye` (composed in float64 on the CPU, so far-away scenes keep their
// precision) takes them to eye space.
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
