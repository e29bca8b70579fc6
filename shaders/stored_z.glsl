// Included by the AO passes (hemisphere, gtao), after they declare view_z_buffer and
// screen_size; INTERPOLATE is a define of their variants. Its CPU twin is gl/twin/depth.py.

// The texel whose centre is `centre` (a texel index + 0.5), read through the buffer's
// nearest-filtering sampler: the same texel as texelFetch at floor(centre) (the scaled
// coordinate is within float rounding of the centre, far from a texel's edge), and on
// llvmpipe faster: a GTAO 4x8 pass 1.39 -> 1.04 times XeGTAO's port in the same run.
float texel_z(vec2 centre) {
    return textureLod(view_z_buffer, centre * (1.0 / screen_size), 0.0).r;
}

// Eye-space z stored at a window position. Nearest filtering by default: the z of one
// real surface. With `interpolate`, bilinear filtering written out with texelFetch (the
// same float32 weights on every driver as in the CPU twin): near a silhouette it blends a
// foreground z with the background's 0 or a far surface, a z that no surface has, and
// samples there come out blocked or not by that blend: a halo along every silhouette.
float stored_z(vec2 pixel) {
#if !defined INTERPOLATE
    return texel_z(floor(pixel) + 0.5);
#else
    ivec2 last = ivec2(screen_size) - 1;
    vec2 u = pixel - 0.5;
    vec2 base = floor(u);
    vec2 f = u - base;
    ivec2 lo = clamp(ivec2(base), ivec2(0), last);
    ivec2 hi = clamp(ivec2(base) + 1, ivec2(0), last);
    vec2 c0 = vec2(lo) + 0.5;
    vec2 c1 = vec2(hi) + 0.5;
    float z00 = texel_z(c0);
    float z10 = texel_z(vec2(c1.x, c0.y));
    float z01 = texel_z(vec2(c0.x, c1.y));
    float z11 = texel_z(c1);
    float bottom = z00 * (1.0 - f.x) + z10 * f.x;
    float top = z01 * (1.0 - f.x) + z11 * f.x;
    return bottom * (1.0 - f.y) + top * f.y;
#endif
}
