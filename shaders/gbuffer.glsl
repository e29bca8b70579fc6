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
    out_position = vec4(v_position, 1.0);
    // w: the eye z again, so that one fetch gives the blur both of what it compares
    out_normal = vec4(surface_normal(v_normal), v_position.z);
    out_material = material;
    out_view_z = v_position.z;
}

#endif
