// Included by the fetch floors (hemisphere_floor, gtao_floor), after they declare
// view_z_buffer: the eye-z fetches one sample makes (four with INTERPOLATE, as
// stored_z.glsl reads), each with one compare and one accumulate.
// A texel read as the AO passes read one (stored_z.glsl: texel_z): through the nearest
// sampler at its centre.
float floor_z(ivec2 q, ivec2 last) {
    return textureLod(view_z_buffer, (vec2(q) + 0.5) * (1.0 / vec2(last + 1)), 0.0).r;
}

float fetches(ivec2 q, ivec2 last, float pz) {
    q = clamp(q, ivec2(0), last);
    float acc = floor_z(q, last) < pz ? 1.0 : 0.0;
#if defined INTERPOLATE
    ivec2 q1 = min(q + 1, last);
    if (floor_z(ivec2(q1.x, q.y), last) < pz) acc += 1.0;
    if (floor_z(ivec2(q.x, q1.y), last) < pz) acc += 1.0;
    if (floor_z(q1, last) < pz) acc += 1.0;
#endif
    return acc;
}
