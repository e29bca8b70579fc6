#version 330 core
// Kernel SSAO pass (Crytek 2007, as LearnOpenGL's SSAO chapter writes it): per pixel, the
// kernel's offsets in the normal-oriented tangent frame, scaled by the radius, projected;
// a sample is occluded when the surface stored at its texel is at least `bias` in front
// of it, and then takes off the range check smoothstep(0, 1, radius / |p.z - stored z|).
// Its CPU twin, gl/techniques/kernel/twin.py, is the same computation in numpy, expression for
// expression (it also says where this departs from LearnOpenGL, and why).

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D position_buffer;  // eye-space xyz; background z = 0 (own pixel only)
uniform sampler2D normal_buffer;    // eye-space normal
uniform sampler2D view_z_buffer;    // eye-space z alone, 4 bytes a texel: the samples' reads
#if defined DYNAMIC_SAMPLES
// One program for every sample count, the count a uniform: drawn while the program of a
// new kernel (SAMPLE_COUNT and KERNEL_SAMPLES, its offsets written out) is compiled, so
// that e / E answer at once. The loop does the same arithmetic in the same order: the
// same visibility.
#define SAMPLE_SLOTS MAX_KERNEL_SAMPLES
uniform int sample_count;
#else
// SAMPLE_COUNT and MAX_KERNEL_SAMPLES: both from gl/techniques/kernel/params.py
#if SAMPLE_COUNT < 1 || SAMPLE_COUNT > MAX_KERNEL_SAMPLES
#error SAMPLE_COUNT must be between 1 and MAX_KERNEL_SAMPLES
#endif
#define SAMPLE_SLOTS SAMPLE_COUNT
#endif
uniform vec3 offsets[SAMPLE_SLOTS];  // the kernel, local frame: +z is the normal
uniform float radius;
uniform float bias;                 // eye-space units
// A perspective projection's only entries for clip x, y: P00, P02, P11, P12; clip w = -z
// (as shaders/hemisphere/hemisphere.glsl).
uniform vec4 projection_xy;
uniform vec2 screen_size;
// INTERLEAVE (a define): the tangent frame from this pixel's noise vector (a 4x4 tile of
// them, window coordinates), the blur pass's 4x4 box then averages the tile.
uniform vec3 noise[16];
// INTERPOLATE (a define, set per program variant): bilinear reads of the eye z

out float visibility;

#include "stored_z.glsl"
#include "points/sample_basis.glsl"

// What every sample of one pixel shares: its projected basis (sample_basis.glsl).
// gl/techniques/kernel/twin.py computes the same expressions in the same order.
struct KernelFrame {
    SampleBasis b;
    vec2 half_size;
};

// One kernel offset o (local frame: +z is the normal): its range-checked occlusion added
// to `occlusion` where the surface stored at its texel is at least the bias in front of
// its sample. No branch: a sample behind the camera or off screen reads the centre texel
// and counts nothing (measured: pass / fetch baseline 1.76 at 64 samples against 1.89
// with `continue`).
void kernel_sample(vec3 o, KernelFrame f, inout float occlusion) {
    float sz = sample_z(f.b, o);
    float clip_w = -sz;
    vec2 clip_xy = sample_clip_xy(f.b, o);
    vec2 pixel = clip_xy * (f.half_size / clip_w) + f.half_size;
    // behind the camera or off screen: not occluded
    bool on = clip_w > 0.0 && pixel.x >= 0.0 && pixel.y >= 0.0 && pixel.x < screen_size.x
          && pixel.y < screen_size.y;
    float z = stored_z(on ? pixel : f.half_size);
    // a background texel (z = 0) occludes nothing; the range check's radius / 0 is +inf,
    // which min() takes to 1 (smoothstep(0, 1, x) written out, as the twin has it)
    float x = min(radius / abs(f.b.pz - z), 1.0);
    occlusion += on && z < 0.0 && z >= sz + bias ? x * x * (3.0 - 2.0 * x) : 0.0;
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
    float len2 = n.x * n.x + n.y * n.y + n.z * n.z;
    if (!(len2 > 1e-12 && len2 < 1e12)) {  // zero or non-finite normal: no hemisphere
        visibility = 1.0;
        return;
    }
    n = n / sqrt(len2);  // a true square root: inversesqrt may be approximate
    // Duff et al. 2017 (gl/basis.py); n.z >= 0 rather than sign(), which is 0 at n.z = 0.
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    vec3 t = vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x);
    vec3 bt = vec3(b, s + n.y * n.y * a, -n.y);
#if defined INTERLEAVE
    // Gram-Schmidt of the noise vector (eye space, as LearnOpenGL uses it); where it is
    // parallel to n, LearnOpenGL's tangent is NaN: Duff's stays
    vec3 r = noise[(texel.y & 3) * 4 + (texel.x & 3)];
    float rn = r.x * n.x + r.y * n.y + r.z * n.z;
    vec3 g = r - n * rn;
    float g2 = g.x * g.x + g.y * g.y + g.z * g.z;
    if (g2 >= 1e-12) {
        t = g / sqrt(g2);
        bt = vec3(n.y * t.z - n.z * t.y, n.z * t.x - n.x * t.z, n.x * t.y - n.y * t.x);
    }
#endif

    KernelFrame f;
    f.b = sample_basis(p, t, bt, n);
    f.half_size = 0.5 * screen_size;
    float occlusion = 0.0;
#if defined DYNAMIC_SAMPLES
    for (int i = 0; i < SAMPLE_SLOTS; ++i) {
        if (i >= sample_count) break;
        kernel_sample(offsets[i], f, occlusion);
    }
#else
    // KERNEL_SAMPLES (a define, gl/techniques/kernel/passes.py): SAMPLE(o) once per offset, in
    // order, each written out as a constant, as the hemisphere pass's rays (hemisphere.glsl)
#define SAMPLE(o) kernel_sample(o, f, occlusion);
    KERNEL_SAMPLES
#undef SAMPLE
#endif
#if defined DYNAMIC_SAMPLES
    float count = float(sample_count);
#else
    float count = float(SAMPLE_COUNT);
#endif
    visibility = clamp(1.0 - occlusion / count, 0.0, 1.0);
}

#endif
