// Included by the horizon techniques' passes (gtao, bitmask) in their fragment stage: what
// their marches share, the inputs and uniforms gl/techniques/slices/passes.py SlicePass
// sets for both, and the functions, the pass's main() among them: the loop over slices
// (slice_setup, add_slice, slice_visibility). A technique writes only what it does with one
// slice's steps (slice_integrals, defined after the include) and declares its own uniforms
// beside it. Its CPU twin is
// gl/techniques/slices/twin.py (acos: gl/techniques/slices/constants.py).

uniform sampler2D normal_buffer;  // eye-space unit normal
uniform sampler2D view_z_buffer;  // eye-space z; background 0. Every point is rebuilt from it
#if defined DYNAMIC_COUNTS
// One program for every slice and step count, the counts uniforms: drawn while the
// program of new counts (SLICES, STEPS: unrolled by llvmpipe) is compiled. The same
// arithmetic in the same order: the same visibility.
#define SLICE_SLOTS MAX_SLICES
#define STEP_SLOTS MAX_STEPS
uniform int slice_count;
uniform int step_count;
uniform vec2 directions[SLICE_SLOTS];  // unit screen directions (x right, y up)
uniform float fractions[STEP_SLOTS];   // step j at fractions[j] of the projected radius
#define SLICE_DIRECTION(k) directions[k]
#define STEP_FRACTION(j) fractions[j]
#else
// the counts' bounds: gl/techniques/slices/constants.py
#if SLICES < 1 || SLICES > MAX_SLICES || STEPS < 1 || STEPS > MAX_STEPS
#error SLICES and STEPS out of range
#endif
#define SLICE_SLOTS SLICES
#define STEP_SLOTS STEPS
// The same directions and fractions as constants of this program (SLICE_DIRECTIONS and
// STEP_FRACTIONS: the uniforms' float32 values written out, slices/passes.py): llvmpipe
// folds them into the unrolled steps (measured: a GTAO 4x8 pass 0.86-0.87 times the one
// that reads them from uniform arrays, the same run).
const vec2 SLICE_DIRECTION_VALUES[SLICES] = SLICE_DIRECTIONS;
const float STEP_FRACTION_VALUES[STEPS] = STEP_FRACTIONS;
#define SLICE_DIRECTION(k) SLICE_DIRECTION_VALUES[k]
#define STEP_FRACTION(j) STEP_FRACTION_VALUES[j]
#endif
uniform float min_step;                // ... plus this many pixels: never the own texel
// the eye point at window position s with eye z: (-z (s.x kx + cx), -z (s.y ky + cy), z)
uniform vec4 unproject;                // (kx, cx, ky, cy): slices/constants.py
uniform float radius_scale;            // the radius in pixels is radius_scale / -z
uniform float radius;                  // eye-space cutoff: farther samples count for nothing
// INTERLEAVE (a define): every slice turned by this pixel's angle in its 4x4 tile
uniform vec2 rotations[16];
uniform vec2 screen_size;
uniform bool cosine_weighted;          // else every direction of the hemisphere weighs 1
// INTERPOLATE (a define): bilinear reads of the eye z (stored_z.glsl); steps then land at
// their exact positions, and with nearest reads at texel centres (offsets rounded)

#include "stored_z.glsl"

const float PI = 3.14159265358979;
const float HALF_PI = 1.57079632679490;

// Abramowitz & Stegun 4.4.46 (gl/techniques/slices/constants.py: polynomial_acos), Horner's
// rule from a7.
float polynomial_acos(float x) {
    float ax = abs(x);
    float poly = -0.0012624911;
    poly = poly * ax + 0.0066700901;
    poly = poly * ax + -0.0170881256;
    poly = poly * ax + 0.0308918810;
    poly = poly * ax + -0.0501743046;
    poly = poly * ax + 0.0889789874;
    poly = poly * ax + -0.2145988016;
    poly = poly * ax + 1.5707963050;
    float r = sqrt(1.0 - ax) * poly;
    return x >= 0.0 ? r : PI - r;
}

// A&S 4.4.45 (gl/techniques/slices/constants.py: short_acos), |error| <= 6.7e-5: for angles
// that only pick a bitmask's sectors.
float short_acos(float x) {
    float ax = abs(x);
    float poly = -0.0187293;
    poly = poly * ax + 0.0742610;
    poly = poly * ax + -0.2121144;
    poly = poly * ax + 1.5707288;
    float r = sqrt(1.0 - ax) * poly;
    return x >= 0.0 ? r : PI - r;
}

// sign(theta) times the integral of the slice's weight from 0 to theta, for an angle given
// with its cosine c and sine sn: cosine-weighted (cos g - cos(2 theta - g) + 2 theta sin g)
// / 4 (the paper's eq. 10, one side; times the projected normal's length by the caller),
// with cos(2 theta - g) = (2 c^2 - 1) cos g + 2 c sn sin g; unweighted 1 - c.
float arc_integral(float theta, float c, float sn, float cos_g, float sin_g) {
    float sign_t = theta >= 0.0 ? 1.0 : -1.0;
    float g = cosine_weighted
        ? (cos_g - ((2.0 * c * c - 1.0) * cos_g + 2.0 * c * sn * sin_g) + 2.0 * theta * sin_g)
          * 0.25
        : 1.0 - c;
    return sign_t * g;
}

// How far (in pixels along the unit screen direction `dir`) a step stays on screen: until
// its exact position passes the outermost texel centres, 0.5 to size - 0.5 (so a step
// rounded to a texel centre, or read bilinearly, never leaves the image). One division
// per slice side, where each step would otherwise compare its position four times.
float reach_limit(vec2 dir, vec2 hi, vec2 lo) {
    float tx = dir.x > 0.0 ? hi.x / dir.x : (dir.x < 0.0 ? lo.x / dir.x : 1e30);
    float ty = dir.y > 0.0 ? hi.y / dir.y : (dir.y < 0.0 ? lo.y / dir.y : 1e30);
    return min(tx, ty);
}

// Where one step reads: the texel centre plus `offset` pixels (rounded to a texel centre
// with nearest reads; bilinear reads at its exact position).
vec2 step_position(vec2 centre, vec2 offset) {
#if !defined INTERPOLATE
    offset = floor(offset + 0.5);  // to a texel centre
#endif
    return centre + offset;
}

// The stored z at step position s, or (off screen: `inside` false) at the pixel's own
// texel, harmlessly: the caller does not count it. Nearest: s is a texel centre, read as
// stored_z reads one (texel_z).
float step_z(vec2 s, vec2 centre, bool inside) {
#if defined INTERPOLATE
    return stored_z(inside ? s : centre);
#else
    return texel_z(inside ? s : centre);
#endif
}

// The way from p to the eye-space point of z `zs` at window position s.
vec3 step_way(vec2 s, float zs, vec3 p) {
    return vec3(-zs * (s.x * unproject.x + unproject.y),
                -zs * (s.y * unproject.z + unproject.w), zs) - p;
}

// How far step j reaches, in pixels: its fraction of the pixel's radius, plus min_step.
float step_reach(int j, float pixel_radius) {
    return STEP_FRACTION(j) * pixel_radius + min_step;
}

// Every step's stored z of one slice along d, both sides, before any of their arithmetic
// (the caller does that after the slice's frame): llvmpipe then has all of the slice's
// texel reads under way together and the frame's arithmetic to do while they arrive
// (measured: a GTAO 4x8 pass 0.86 times the one that reads each step just before its
// arithmetic, 1x2 0.87). STEPS is a define: a loop of known length, which llvmpipe unrolls.
void slice_reads(vec2 d, vec2 centre, float pixel_radius, float limit_minus,
                 float limit_plus, out float z_minus[STEP_SLOTS], out float z_plus[STEP_SLOTS]) {
    for (int j = 0; j < STEP_SLOTS; ++j) {
#if defined DYNAMIC_COUNTS
        if (j >= step_count) break;
#endif
        float reach = step_reach(j, pixel_radius);
        z_minus[j] = step_z(step_position(centre, reach * -d), centre, reach <= limit_minus);
        z_plus[j] = step_z(step_position(centre, reach * d), centre, reach <= limit_plus);
    }
}

// A pixel's frame for its march (gl/techniques/slices/twin.py: pixel_frame): its texel centre,
// normal (as stored: the slice frame divides by its projected length), the eye-space point
// its z gives at the texel centre, the unit view vector towards the eye, the radius in
// pixels, the reach to the outermost texel centres, and (INTERLEAVE) its slices' turn.
// Needs normal_buffer, radius_scale and rotations besides the uniforms above. False where
// there is nothing to occlude: the background, or a zero or non-finite normal.
struct PixelFrame {
    vec2 centre;
    vec3 n;
    vec3 p;
    vec3 v;
    float pixel_radius;
    vec2 hi;
    vec2 lo;
    vec2 turn;
};

bool pixel_frame(ivec2 texel, out PixelFrame f) {
    // no early return: llvmpipe runs a function's returns as masks (measured: the
    // bitmask pass 16 % slower with them); the caller returns on false
    f.centre = vec2(texel) + 0.5;
    float z = texel_z(f.centre);
    f.n = textureLod(normal_buffer, f.centre * (1.0 / screen_size), 0.0).xyz;
    float len2 = dot(f.n, f.n);
    f.p = vec3(-z * (f.centre.x * unproject.x + unproject.y),
               -z * (f.centre.y * unproject.z + unproject.w), z);
    vec3 p = f.p;
    float inv_len = 1.0 / sqrt((p.x * p.x + p.y * p.y) + p.z * p.z);
    f.v = vec3(-p.x * inv_len, -p.y * inv_len, -p.z * inv_len);  // towards the eye
    f.pixel_radius = radius_scale / -z;
    f.hi = screen_size - 0.5 - f.centre;  // to the outermost texel centres
    f.lo = 0.5 - f.centre;
#if defined INTERLEAVE
    f.turn = rotations[(texel.y & 3) * 4 + (texel.x & 3)];
#else
    f.turn = vec2(1.0, 0.0);
#endif
    // the background (z = 0) and a zero or non-finite normal: nothing to occlude
    return z != 0.0 && len2 > 1e-12 && len2 < 1e12;
}

// The frame of the slice along screen direction d (gl/techniques/slices/twin.py: slice_frame):
// d, the plane's unit o (the part of (d, 0) orthogonal to v) and 1 / |o| before
// normalising; the normal projected into the plane, its length and its angle gamma from v
// (positive towards +d); which ends a normal seen from behind clips. False where the
// normal is orthogonal to the slice (no arc).
struct SliceFrame {
    vec2 d;
    vec3 o;
    float inv_o;
    float len;
    float cos_g;
    float sin_g;
    float gamma;
    bool clip_minus;
    bool clip_plus;
};

// Slice k's unit screen direction: SLICE_DIRECTION(k), turned by the pixel's turn.
vec2 slice_direction(int k, PixelFrame px) {
    vec2 d = SLICE_DIRECTION(k);
#if defined INTERLEAVE
    vec2 cs = px.turn;
    d = vec2(cs.x * d.x - cs.y * d.y, cs.y * d.x + cs.x * d.y);
#endif
    return d;
}

bool slice_frame(vec2 d, PixelFrame px, out SliceFrame sl) {
    sl.d = d;
    vec3 v = px.v;
    vec3 n = px.n;
    // the slice plane holds v and o, the unit part of (d, 0) orthogonal to v
    float dv = d.x * v.x + d.y * v.y;
    vec3 o = vec3(d.x - dv * v.x, d.y - dv * v.y, -dv * v.z);
    sl.inv_o = 1.0 / sqrt((o.x * o.x + o.y * o.y) + o.z * o.z);
    o = vec3(o.x * sl.inv_o, o.y * sl.inv_o, o.z * sl.inv_o);
    sl.o = o;
    // the normal in the slice plane: length L, angle gamma from v (positive towards +d)
    float n_v = (n.x * v.x + n.y * v.y) + n.z * v.z;
    float n_o = (n.x * o.x + n.y * o.y) + n.z * o.z;
    sl.len = sqrt(n_v * n_v + n_o * n_o);
    if (!(sl.len > 0.0)) return false;  // the normal is orthogonal to the slice: no arc
    sl.cos_g = n_v / sl.len;
    sl.sin_g = n_o / sl.len;
    sl.gamma = (n_o >= 0.0 ? 1.0 : -1.0) * polynomial_acos(clamp(sl.cos_g, -1.0, 1.0));
    sl.clip_minus = n_v < 0.0 && n_o < 0.0;
    sl.clip_plus = n_v < 0.0 && n_o > 0.0;
    return true;
}

// The ends of the normal's hemisphere in a slice, [a0, b0]: gamma -+ pi/2, or the side's
// far end (-+pi) where a normal seen from behind takes it past that end (clipped); their
// sines, and their cosines to v, the lowest horizons (+-sin gamma, or -1 where clipped).
// Made where they are used (after a step loop, not across it: llvmpipe keeps fewer values
// alive through the unrolled steps).
struct HemisphereEnds {
    float a0;
    float a0_sin;
    float b0;
    float b0_sin;
    float low_minus;
    float low_plus;
};

HemisphereEnds hemisphere_ends(SliceFrame sl) {
    HemisphereEnds e;
    e.a0 = sl.clip_minus ? -PI : sl.gamma - HALF_PI;
    e.a0_sin = sl.clip_minus ? 0.0 : -sl.cos_g;
    e.b0 = sl.clip_plus ? PI : sl.gamma + HALF_PI;
    e.b0_sin = sl.clip_plus ? 0.0 : sl.cos_g;
    e.low_minus = sl.clip_minus ? -1.0 : sl.sin_g;
    e.low_plus = sl.clip_plus ? -1.0 : -sl.sin_g;
    return e;
}

// The slice's open integral: the whole (clipped) hemisphere's arc, not yet times L.
float whole_arc(SliceFrame sl, HemisphereEnds e) {
    return arc_integral(e.b0, e.low_plus, e.b0_sin, sl.cos_g, sl.sin_g)
         - arc_integral(e.a0, e.low_minus, e.a0_sin, sl.cos_g, sl.sin_g);
}

// One slice's march before its steps' arithmetic, the same for every slice technique: its
// direction (turned for this pixel), each side's reach limit, every step's stored z (read
// first: slice_reads) and its frame. False where the slice has no arc (slice_frame): the
// caller goes on to the next slice.
struct SliceSetup {
    vec2 d;
    float limit_minus;
    float limit_plus;
    float z_minus[STEP_SLOTS];
    float z_plus[STEP_SLOTS];
};

bool slice_setup(int k, PixelFrame px, out SliceSetup m, out SliceFrame sl) {
    m.d = slice_direction(k, px);
    m.limit_minus = reach_limit(-m.d, px.hi, px.lo);
    m.limit_plus = reach_limit(m.d, px.hi, px.lo);
    slice_reads(m.d, px.centre, px.pixel_radius, m.limit_minus, m.limit_plus, m.z_minus,
                m.z_plus);
    return slice_frame(m.d, px, sl);
}

// A slice's visible and open integrals into the pixel's sums: times L where the directions
// are cosine-weighted, and (AZIMUTH_WEIGHTS, GTAO's option) times the azimuth span about v.
void add_slice(SliceFrame sl, vec3 v, float part, float whole, inout float visible_sum,
               inout float total_sum) {
    if (cosine_weighted) {
        part = sl.len * part;
        whole = sl.len * whole;
    }
#if defined AZIMUTH_WEIGHTS
    float span = v.z * (sl.inv_o * sl.inv_o);
    part = part * span;
    whole = whole * span;
#endif
    visible_sum += part;
    total_sum += whole;
}

// The visible integrals over the open ones: an open plane is 1 for any slice count.
float slice_visibility(float visible_sum, float total_sum) {
    return total_sum > 0.0 ? clamp(visible_sum / total_sum, 0.0, 1.0) : 1.0;
}

// What a slice technique makes of one slice, defined by it after this file: the slice's
// visible and open integrals (x, y), before add_slice's weights. ``m`` holds its steps'
// stored z, ``sl`` its frame.
vec2 slice_integrals(PixelFrame px, SliceSetup m, SliceFrame sl);

out float visibility;

// Every slice technique's main(): the pixel's frame (nothing to occlude: open), each
// slice's setup and integrals, their weighted sums, and the visible over the open.
void main() {
    PixelFrame px;
    if (!pixel_frame(ivec2(gl_FragCoord.xy), px)) {  // nothing to occlude
        visibility = 1.0;
        return;
    }
    float visible_sum = 0.0;
    float total_sum = 0.0;
    for (int k = 0; k < SLICE_SLOTS; ++k) {
#if defined DYNAMIC_COUNTS
        if (k >= slice_count) break;
#endif
        SliceSetup m;  // every step's stored z first, then the slice's frame
        SliceFrame sl;
        if (!slice_setup(k, px, m, sl)) continue;
        vec2 integrals = slice_integrals(px, m, sl);
        add_slice(sl, px.v, integrals.x, integrals.y, visible_sum, total_sum);
    }
    visibility = slice_visibility(visible_sum, total_sum);
}
