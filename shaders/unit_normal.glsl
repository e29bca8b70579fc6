// Included by the passes that draw the scene's objects (gbuffer, forward), fragment stage.
// Interpolated normals are shorter than 1; a zero normal (degenerate triangle) stays zero
// so the SSAO pass can recognise it instead of dividing by zero.
vec3 unit_normal(vec3 v) {
    float len2 = dot(v, v);
    return len2 > 0.0 ? v * inversesqrt(len2) : vec3(0.0);
}
