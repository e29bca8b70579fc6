#version 330 core
// G-buffer (material properties) pass: one multiple-render-target write per fragment.
// The material's id is a uniform (constant over an object); the diffuse colour is the
// material's times the vertex colour times its texture (surface.glsl). Back faces follow
// the material (Material.back_faces): culled per object by the pass, or drawn with their
// normal turned toward the viewer (surface_normal), or, for the scene's own primitives,
// as stored: a plane seen from below keeps its +y normal, and SSAO finds it occluded.

#if defined VERTEX_SHADER

#include "object_vertex.glsl"

#elif defined FRAGMENT_SHADER

#include "unit_normal.glsl"
#include "surface.glsl"
#if defined FRAMEWORK_GBUFFER
#include "framework_gbuffer.glsl"
#endif

uniform int material;

in vec3 v_position;
in vec3 v_normal;

layout(location = 0) out vec4 out_diffuse;
layout(location = 1) out vec4 out_position;  // background stays 0 (the clear value)
layout(location = 2) out vec4 out_normal;
layout(location = 3) out int out_material;
layout(location = 4) out float out_view_z;  // eye-space z alone: what SSAO samples read

void main() {
    out_diffuse = vec4(surface_diffuse(), 1.0);  // stored in 8 bits
    vec3 p = v_position;
    vec3 n = surface_normal(v_normal);
#if defined FRAMEWORK_GBUFFER
    // the CS5625 framework's precision: its half floats and normal encoding
    p = half_toward_zero(p);
    n = framework_normal(n);
#endif
    out_position = vec4(p, 1.0);
    // w: the eye z again, so that one fetch gives the blur both of what it compares
    out_normal = vec4(n, p.z);
    out_material = material;
    out_view_z = p.z;
}

#endif
