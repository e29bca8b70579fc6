#version 330 core
// Forward pass: the final image drawn straight from the objects, with the final pass's
// lighting (lighting.glsl), when nothing else needs the g-buffers (SSAO and silhouettes
// off, no g-buffer asked for): one colour target instead of five, and no screen pass.
// The diffuse colour is rounded as the g-buffer's 8-bit target stores it, and the
// material's parameters arrive as the final pass looks them up by id, so that both paths
// give the same picture (tested: within one 8-bit step).

#if defined VERTEX_SHADER

#include "object_vertex.glsl"

#elif defined FRAGMENT_SHADER

#include "unit_normal.glsl"
#include "lighting.glsl"
#include "surface.glsl"

uniform vec3 params;  // the material's: x 0 Lambert, 1 Blinn-Phong; y specular; z shininess

in vec3 v_position;
in vec3 v_normal;

out vec4 color;

void main() {
    vec3 albedo = surface_diffuse();  // as the g-buffer's 8-bit target stores it
    color = vec4(clamp(shade(v_position, surface_normal(v_normal), albedo, params), 0.0, 1.0),
                 1.0);
}

#endif
