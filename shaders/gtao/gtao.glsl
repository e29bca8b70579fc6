#version 330 core
// GTAO pass: horizon-based ambient occlusion (Jimenez et al. 2016; Intel's XeGTAO for the
// choices the paper leaves open). Per pixel, SLICES screen directions; along each, both
// ways, STEPS depth samples out to the projected radius; each side keeps its highest
// horizon; the normal is projected into the slice plane and the cosine-weighted visible
// arc between the two horizons is integrated in closed form. Its CPU twin,
// gl/techniques/gtao/twin.py, is the same computation in numpy, expression for expression; its
// docstring states the conventions and where they depart from XeGTAO.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

// the march's inputs and uniforms, and its functions
#include "slices/slice_march.glsl"

uniform float horizon_epsilon;         // a step raises a horizon by more than this only
// FALLOFF (a define): a sample's horizon is blended towards the side's lowest over the
// last part of the radius, weight clamp(distance mul + add, 0, 1)
uniform vec2 falloff_terms;            // (mul, add)
// AZIMUTH_WEIGHTS (a define): each slice's integrals weighted by the azimuth span about v
// its screen direction stands for, cos(beta) / |o|^2 (gl/techniques/gtao/params.py)


// The horizon cosine one step offers: of the angle between the view vector and the way
// from p to the point at window position s with stored z `zs`; `low` (no occlusion) off
// screen (`inside` false), on the background, at p itself and beyond the radius. Written
// without branches: every lane of llvmpipe's vectors runs every instruction anyway.
float step_cos(vec2 s, float zs, vec3 p, vec3 v, float low, bool inside) {
    vec3 e = step_way(s, zs, p);
    float dist2 = (e.x * e.x + e.y * e.y) + e.z * e.z;
#if defined FALLOFF
    float c = ((e.x * v.x + e.y * v.y) + e.z * v.z) / sqrt(dist2);
    float weight = clamp(sqrt(dist2) * falloff_terms.x + falloff_terms.y, 0.0, 1.0);
    c = low + (c - low) * weight;
    bool counts = inside && zs < 0.0 && dist2 > 0.0;
#else
    float c = ((e.x * v.x + e.y * v.y) + e.z * v.z) / sqrt(dist2);
    bool counts = inside && zs < 0.0 && dist2 > 0.0 && dist2 <= radius * radius;
#endif
    return counts ? c : low;
}

// One slice: each side's horizon, the highest of its steps', and the integral of the
// visible arc between them against the whole (clipped) hemisphere's.
vec2 slice_integrals(PixelFrame px, SliceSetup m, SliceFrame sl) {
    vec3 p = px.p;
    vec3 v = px.v;
    vec2 centre = px.centre;
    vec2 d = m.d;
    // each side's lowest horizon: the hemisphere's end (cos(gamma -+ pi/2) = +-sin
    // gamma), or the side's far end (-1) where a normal seen from behind takes the
    // hemisphere past it (clipped)
    HemisphereEnds e = hemisphere_ends(sl);
    float low_minus = e.low_minus;
    float low_plus = e.low_plus;
    float c_minus = low_minus;
    float c_plus = low_plus;
    for (int j = 0; j < STEP_SLOTS; ++j) {
#if defined DYNAMIC_COUNTS
        if (j >= step_count) break;
#endif
        float reach = step_reach(j, px.pixel_radius);
        c_minus = max(c_minus, step_cos(step_position(centre, reach * -d), m.z_minus[j], p,
                                        v, low_minus, reach <= m.limit_minus));
        c_plus = max(c_plus, step_cos(step_position(centre, reach * d), m.z_plus[j], p,
                                      v, low_plus, reach <= m.limit_plus));
    }
    // the visible arc [h_minus, h_plus]: a side's horizon where a step raised it (and
    // the hemisphere reaches that side), else the hemisphere's end [a0, b0]
    bool raised_minus = c_minus > low_minus + horizon_epsilon && !sl.clip_plus;
    bool raised_plus = c_plus > low_plus + horizon_epsilon && !sl.clip_minus;
    float hc_minus = raised_minus ? clamp(c_minus, -1.0, 1.0) : low_minus;
    float hc_plus = raised_plus ? clamp(c_plus, -1.0, 1.0) : low_plus;
    float h_minus = raised_minus ? -polynomial_acos(hc_minus) : e.a0;
    float h_plus = raised_plus ? polynomial_acos(hc_plus) : e.b0;
    float hs_minus = raised_minus ? -sqrt(1.0 - hc_minus * hc_minus) : e.a0_sin;
    float hs_plus = raised_plus ? sqrt(1.0 - hc_plus * hc_plus) : e.b0_sin;
    float part = h_plus > h_minus
        ? arc_integral(h_plus, hc_plus, hs_plus, sl.cos_g, sl.sin_g)
          - arc_integral(h_minus, hc_minus, hs_minus, sl.cos_g, sl.sin_g)
        : 0.0;
    float whole = whole_arc(sl, e);
    return vec2(part, whole);
}

#endif
