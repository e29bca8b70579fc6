// Included by the AO passes (hemisphere, gtao), after they declare view_z_buffer and
// screen_size; INTERPOLATE is a define of their variants. Its CPU twin is gl/twin/depth.py.
// Eye-space z stored at a window position. Nearest filtering by default: the z of one
// real surface. With `interpolate`, bilinear filtering written out with texelFetch (the
// same float32 weights on every driver as in the CPU twin): near a silhouette it blends a
// foreground z with the background's 0 or a far surface, a z that no surface has, and
// samples there come out blocked or not by that blend: a halo along every silhouette.
float stored_z(vec2 pixel) {
#if !defined INTERPOLATE
    return texelFetch(view_z_buffer, ivec2(floor(pixel)), 0).r;
#else
    ivec2 last = ivec2(screen_size) - 1;
    vec2 u = pixel - 0.5;
    vec2 base = floor(u);
    vec2 f = u - base;
    ivec2 lo = clamp(ivec2(base), ivec2(0), last);
    ivec2 hi = clamp(ivec2(base) + 1, ivec2(0), last);
    float z00 = texelFetch(view_z_buffer, lo, 0).r;
    float z10 = texelFetch(view_z_buffer, ivec2(hi.x, lo.y), 0).r;
    float z01 = texelFetch(view_z_buffer, ivec2(lo.x, hi.y), 0).r;
    float z11 = texelFetch(view_z_buffer, hi, 0).r;
    float bottom = z00 * (1.0 - f.x) + z10 * f.x;
    float top = z01 * (1.0 - f.x) + z11 * f.x;
    return bottom * (1.0 - f.y) + top * f.y;
#endif
}
