#version 330 core
// Visibility bitmask pass (Therrien, Levesque, Gilet 2023, its AO part): GTAO's slices and
// steps, with a bitmask of SECTORS sectors of the normal's half circle per slice in place of
// two horizons. A step that counts marks occluded the sectors between the angle of the way to
// its point and of the way to the point `thickness` behind it (along the view vector); the
// visibility is the cosine-weighted integral of the open sectors over the whole half circle's.
// Its CPU twin, gl/techniques/bitmask/twin.py, is the same computation in numpy, expression for
// expression; its docstring states the sector convention.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

// the march's inputs and uniforms, and its functions
#include "slices/slice_march.glsl"

uniform float thickness;               // how far behind its point a step's occluder reaches
// sector boundary k at gamma + sector_offsets[k], its (cos, sin) the normal's turned by
// sector_turns[k]; sector k's integral sigma (cos gamma X + sin gamma Y) with (X, Y) =
// sector_weights[k], and the sums of those over each nibble of the mask in sector_nibbles
// (gl/techniques/bitmask/params.py)
uniform float sector_offsets[SECTORS + 1];
uniform vec2 sector_turns[SECTORS + 1];
uniform vec2 sector_weights[SECTORS];
uniform vec2 sector_nibbles[SECTORS * 4];
uniform float sector_epsilon;          // of a sector: a narrower overlap occludes nothing


const float INV_PI = 0.318309886183791;
const float SECTOR_SCALE = float(SECTORS) * INV_PI;  // sectors per radian

// the lowest n bits, n from 0 to SECTORS (a shift by 32 is undefined in GLSL)
uint low_bits(int n) {
    return n >= SECTORS ? 0xFFFFFFFFu : (1u << uint(n)) - 1u;
}

// The sectors one step marks occluded: those between the sector coordinates u of the way
// to its point (at window position s, stored z `zs`) and of the way to the point thickness
// behind it, clamped to the normal's half circle; none if it does not count (off screen,
// background, p itself, beyond the radius). `sgn` is the side: -1 for -d, +1 for +d.
uint step_bits(vec2 s, float zs, vec3 p, vec3 v, float gamma, float sgn, bool inside) {
    vec3 e = step_way(s, zs, p);
    float dist2 = (e.x * e.x + e.y * e.y) + e.z * e.z;
    bool counts = inside && zs < 0.0 && dist2 > 0.0 && dist2 <= radius * radius;
    float ev = (e.x * v.x + e.y * v.y) + e.z * v.z;
    float cos_front = ev / sqrt(dist2);
    // the point thickness behind, e - v t: its dot with v is e.v - t, its squared length
    // |e|^2 - 2 t e.v + t^2
    float cos_back = (ev - thickness) / sqrt((dist2 - 2.0 * thickness * ev)
                                             + thickness * thickness);
    float theta_front = sgn * short_acos(clamp(cos_front, -1.0, 1.0));
    float theta_back = sgn * short_acos(clamp(cos_back, -1.0, 1.0));
    float u_front = clamp(((theta_front - gamma) + HALF_PI) * INV_PI, 0.0, 1.0);
    float u_back = clamp(((theta_back - gamma) + HALF_PI) * INV_PI, 0.0, 1.0);
    float lo = min(u_front, u_back);
    float hi = max(u_front, u_back);
    int start = int(floor(lo * float(SECTORS) + sector_epsilon));
    int end = int(ceil(hi * float(SECTORS) - sector_epsilon));
    return counts && end > start ? low_bits(end) & ~low_bits(start) : 0u;
}

// The sector weights summed over the set bits of m, those below sector k0 with the sign
// -1: one look-up per nibble (a nibble below k0's own: -1, from it on: +1), then k0's own
// nibble's bits below k0 taken off twice; in that order, as the twin adds them (measured:
// 0.91-0.92 times the pass that summed the mask and its bits below k0 apart, 16 look-ups).
vec2 signed_sector_sum(uint m, int k0) {
    int g0 = k0 / 4;
    vec2 total = vec2(0.0);
    for (int g = 0; g < SECTORS / 4; ++g) {
        vec2 t = sector_nibbles[g * 16 + int((m >> uint(4 * g)) & 15u)];
        total += g < g0 ? -t : t;
    }
    int last = SECTORS / 4 - 1;
    int gc = min(g0, last);
    uint below = g0 <= last ? (m >> uint(4 * gc)) & ((1u << uint(k0 - 4 * g0)) - 1u) : 0u;
    return total - 2.0 * sector_nibbles[gc * 16 + int(below)];
}

// sign(theta) times the integral of the slice's weight from 0 to sector boundary k, its
// angle clamped to the slice's far ends -+pi (a normal seen from behind passes them)
float boundary_integral(int k, float gamma, float cos_g, float sin_g) {
    float theta = gamma + sector_offsets[k];
    vec2 t = sector_turns[k];
    float c = cos_g * t.x - sin_g * t.y;
    float s = sin_g * t.x + cos_g * t.y;
    bool beyond = theta > PI || theta < -PI;
    theta = theta > PI ? PI : (theta < -PI ? -PI : theta);
    return arc_integral(theta, beyond ? -1.0 : c, beyond ? 0.0 : s, cos_g, sin_g);
}

// One slice: its steps' sectors, marked in a mask, and the integral of the open ones
// against the whole half circle's.
vec2 slice_integrals(PixelFrame px, SliceSetup m, SliceFrame sl) {
    vec3 p = px.p;
    vec3 v = px.v;
    vec2 centre = px.centre;
    vec2 d = m.d;
    float cos_g = sl.cos_g;
    float sin_g = sl.sin_g;
    float gamma = sl.gamma;
    uint mask = 0u;
    // side -d's steps, then side +d's (the twin's order; the mask is their union)
    for (int j = 0; j < STEP_SLOTS; ++j) {
#if defined DYNAMIC_COUNTS
        if (j >= step_count) break;
#endif
        float reach = step_reach(j, px.pixel_radius);
        mask |= step_bits(step_position(centre, reach * -d), m.z_minus[j], p, v, gamma,
                          -1.0, reach <= m.limit_minus);
    }
    for (int j = 0; j < STEP_SLOTS; ++j) {
#if defined DYNAMIC_COUNTS
        if (j >= step_count) break;
#endif
        float reach = step_reach(j, px.pixel_radius);
        mask |= step_bits(step_position(centre, reach * d), m.z_plus[j], p, v, gamma,
                          1.0, reach <= m.limit_plus);
    }
    // the whole half circle (clipped where a normal seen from behind passes an end), as
    // GTAO's open arc, then its occluded sectors' integrals, boundary by boundary
    float whole = whole_arc(sl, hemisphere_ends(sl));
    // by the sector table: constants times the normal's cosine and sine, the sectors
    // below k0 (theta < 0 at their middles) with the sign -1; the sector holding
    // theta = 0 exactly from its boundaries
    float x = (HALF_PI - gamma) * SECTOR_SCALE;  // in sectors from the -d end
    int k0 = clamp(int(ceil(x - 0.5)), 0, SECTORS);
    vec2 sums = signed_sector_sum(mask, k0);
    float occluded = cos_g * sums.x + sin_g * sums.y;
    int ks = clamp(int(floor(x)), 0, SECTORS - 1);
    float exact = boundary_integral(ks + 1, gamma, cos_g, sin_g)
                - boundary_integral(ks, gamma, cos_g, sin_g);
    float in_table = (ks >= k0 ? 1.0 : -1.0)
        * (cos_g * sector_weights[ks].x + sin_g * sector_weights[ks].y);
    occluded = occluded + float((mask >> uint(ks)) & 1u) * (exact - in_table);
    if (sl.clip_minus || sl.clip_plus) {
        // a normal seen from behind takes the half circle past an end: the clipped
        // angles, boundary by boundary
        occluded = 0.0;
        float f_prev = boundary_integral(0, gamma, cos_g, sin_g);
        for (int s = 0; s < SECTORS; ++s) {
            float f_next = boundary_integral(s + 1, gamma, cos_g, sin_g);
            occluded = occluded + float((mask >> uint(s)) & 1u) * (f_next - f_prev);
            f_prev = f_next;
        }
    }
    return vec2(whole - occluded, whole);
}

#endif
