// Included by the fetch floors (hemisphere_floor, gtao_floor), after they declare
// view_z_buffer: the eye-z fetches one sample makes (four with INTERPOLATE, as
// stored_z.glsl reads), each with one compare and one accumulate.
float fetches(ivec2 q, ivec2 last, float pz) {
    q = clamp(q, ivec2(0), last);
    float acc = texelFetch(view_z_buffer, q, 0).r < pz ? 1.0 : 0.0;
#if defined INTERPOLATE
    ivec2 q1 = min(q + 1, last);
    if (texelFetch(view_z_buffer, ivec2(q1.x, q.y), 0).r < pz) acc += 1.0;
    if (texelFetch(view_z_buffer, ivec2(q.x, q1.y), 0).r < pz) acc += 1.0;
    if (texelFetch(view_z_buffer, q1, 0).r < pz) acc += 1.0;
#endif
    return acc;
}
