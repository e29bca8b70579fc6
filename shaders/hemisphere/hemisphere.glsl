#version 330 core
// Hemisphere SSAO pass: the assignment's algorithm. For each pixel, rays on the surface of
// the normal-oriented hemisphere of the given radius are projected to the screen; a sample
// is blocked when the surface stored at its pixel is in front of it. Its CPU twin,
// gl/techniques/hemisphere/twin.py, is the same computation in numpy, expression for expression.

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;  // eye-space xyz; background z = 0 (own pixel only)
uniform sampler2D normal_buffer;    // eye-space unit normal
uniform sampler2D view_z_buffer;    // eye-space z alone, 4 bytes a texel: the samples' reads
#if defined DYNAMIC_RAYS
// One program for every ray count, the count a uniform: drawn while the program of a new
// ray set (RAY_COUNT and RAY_SAMPLES, its rays written out) is compiled, so that e / E
// answer at once. The loop does the same arithmetic in the same order: the same
// visibility.
#define RAY_SLOTS MAX_RAYS
uniform int ray_count;
#else
#if RAY_COUNT < 1 || RAY_COUNT > MAX_RAYS  // both defines come from gl/rays.py
#error RAY_COUNT must be between 1 and MAX_RAYS
#endif
#define RAY_SLOTS RAY_COUNT
#endif
uniform vec3 rays[RAY_SLOTS];       // local frame: +z is the normal
uniform float radius;
// A perspective projection's only entries for clip x, y: P00, P02, P11, P12; clip w = -z.
// The products and sums are those of the full matrix product minus exact zeros, so the
// result is the same to the bit (gl/techniques/hemisphere/twin.py does the full product).
uniform vec4 projection_xy;
uniform vec2 screen_size;
uniform bool cosine_weighted;
// INTERLEAVE (a define): turn the rays about the normal by the angle of this pixel's place
// in a 4x4 tile (gl/rays.py); the blur pass then averages the tile.
uniform vec2 rotations[16];
// INTERPOLATE (a define, set per program variant): bilinear reads of the eye z
// OWN_TEXEL (a define): the inspector's own-texel rule (below); without it, the rule the
// assignment states alone: blocked where the stored surface is in front of the sample

out float visibility;

#include "stored_z.glsl"
#include "points/sample_basis.glsl"

// What every ray of one pixel shares: its projected basis (sample_basis.glsl), and the
// weight dot(N, d), linear in the ray too. gl/techniques/hemisphere/twin.py computes the same
// expressions in the same order.
struct RayFrame {
    ivec2 texel;
    bool front_facing;  // the pixel's surface faces the eye
    SampleBasis b;
    vec3 nw;            // (N.T, N.B, N.N): the weight's terms
    vec2 half_size;
};

// One ray r (local frame: +z is the normal): its weight added to weight_sum, and to
// blocked_sum where the surface stored at its pixel is in front of its sample.
void ray_sample(vec3 r, RayFrame f, inout float weight_sum, inout float blocked_sum) {
    float w = cosine_weighted ? f.nw.x * r.x + f.nw.y * r.y + f.nw.z * r.z : 1.0;
    weight_sum += w;
    float sz = sample_z(f.b, r);
    float clip_w = -sz;
    vec2 clip_xy = sample_clip_xy(f.b, r);
    vec2 pixel = clip_xy * (f.half_size / clip_w) + f.half_size;
    // behind the camera or off screen: unblocked. On a surface that faces the camera, a
    // sample in the pixel's own texel is never blocked either (OWN_TEXEL): the surface
    // stored there is p itself, and a sample on the camera's side of p's tangent plane
    // cannot lie behind it. Without this rule a tiny radius on a tilted plane gives
    // self-occlusion acne. (A back-facing surface, like the ground plane seen from below,
    // has its whole hemisphere behind it and stays occluded.)
    bool on = clip_w > 0.0 && pixel.x >= 0.0 && pixel.y >= 0.0
          && pixel.x < screen_size.x && pixel.y < screen_size.y
#if defined OWN_TEXEL
          && !(f.front_facing && ivec2(floor(pixel)) == f.texel)
#endif
          ;
    // No branch per ray: one that does not count reads the pixel's own texel and adds
    // nothing (measured: 0.83-0.95 times the pass with a `continue` for each case, the same
    // run, 16-64 rays; bit for bit the same visibility)
    float z = stored_z(on ? pixel : vec2(f.texel) + 0.5);
    blocked_sum += (on && z < 0.0 && sz < z) ? w : 0.0;
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    // through the nearest samplers at the texel's centre (stored_z.glsl: texel_z)
    vec2 uv = (vec2(texel) + 0.5) * (1.0 / screen_size);
    vec3 p = textureLod(position_buffer, uv, 0.0).xyz;
    if (p.z == 0.0) {  // background: nothing to occlude
        visibility = 1.0;
        return;
    }
    vec3 n = textureLod(normal_buffer, uv, 0.0).xyz;
    float len2 = dot(n, n);
    if (!(len2 > 1e-12 && len2 < 1e12)) {  // zero or non-finite normal: no hemisphere
        visibility = 1.0;
        return;
    }
    // Duff et al. 2017; n.z >= 0 rather than sign(), which is 0 at n.z = 0.
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bt = vec3(b, s + n.y * n.y * a, -n.y);
#if defined INTERLEAVE
    // rotating every ray by an angle about N is rotating the tangent frame the other way
    vec2 cs = rotations[(texel.y & 3) * 4 + (texel.x & 3)];
    vec3 t0 = t;
    t = cs.x * t0 + cs.y * bt;
    bt = cs.x * bt - cs.y * t0;
#endif

    RayFrame f;
    f.texel = texel;
    f.front_facing = n.x * p.x + n.y * p.y + n.z * p.z < 0.0;  // the eye is at 0
    f.b = sample_basis(p, t, bt, n);
    f.nw = vec3(dot(n, t), dot(n, bt), dot(n, n));
    f.half_size = 0.5 * screen_size;
    float blocked_sum = 0.0;
    float weight_sum = 0.0;
#if defined DYNAMIC_RAYS
    for (int i = 0; i < RAY_SLOTS; ++i) {
        if (i >= ray_count) break;
        ray_sample(rays[i], f, weight_sum, blocked_sum);
    }
#else
    // RAY_SAMPLES (a define, gl/techniques/hemisphere/passes.py): RAY(r) once per ray, in
    // order, each ray written out as a constant: no loop (llvmpipe's compiler unrolls none of
    // more than 32 iterations) and no uniform reads; the arithmetic is the loop's, in the same
    // order (measured: 0.54-0.62 times the unrolled loop over the uniform array, 16-128 rays,
    // the same run; bit for bit the same visibility).
#define RAY(r) ray_sample(r, f, weight_sum, blocked_sum);
    RAY_SAMPLES
#undef RAY
#endif
    visibility = weight_sum > 0.0 ? clamp(1.0 - blocked_sum / weight_sum, 0.0, 1.0) : 1.0;
}

#endif
