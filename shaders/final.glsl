#version 330 core
// Ubershader: the lit colour (Lambert or Blinn-Phong, per material, with an ambient term)
// times visibility. With SSAO off the pipeline does not run the SSAO pass and neither
// USE_VISIBILITY nor USE_BLURRED is defined: visibility is 1. (The pass compiles one
// program per combination of these defines and LIGHT_COUNT.)

#if defined VERTEX_SHADER

#include "fullscreen.glsl"

#elif defined FRAGMENT_SHADER

uniform sampler2D diffuse_buffer;
uniform sampler2D position_buffer;
uniform sampler2D normal_buffer;
uniform isampler2D material_buffer;
uniform sampler2D visibility_buffer;
uniform sampler2D blurred_visibility_buffer;  // interleaved SSAO, after its blur
uniform sampler2D silhouette_buffer;

uniform vec3 background;
uniform vec3 materials[MAX_MATERIALS];   // x: 0 Lambert, 1 Blinn-Phong; y: specular; z: shininess

#include "lighting.glsl"

out vec4 color;

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    vec4 position = texelFetch(position_buffer, texel, 0);
    vec3 lit;
    if (position.z == 0.0) {
        lit = background;
    } else {
        vec3 albedo = texelFetch(diffuse_buffer, texel, 0).rgb;
        vec3 n = texelFetch(normal_buffer, texel, 0).xyz;
        int id = texelFetch(material_buffer, texel, 0).r;
        vec3 params = materials[clamp(id, 0, MAX_MATERIALS - 1)];
        lit = shade(position.xyz, n, albedo, params);
#if defined USE_BLURRED
        lit *= texelFetch(blurred_visibility_buffer, texel, 0).r;
#elif defined USE_VISIBILITY
        lit *= texelFetch(visibility_buffer, texel, 0).r;
#endif
    }
#if defined USE_SILHOUETTE
    lit *= 1.0 - 0.85 * texelFetch(silhouette_buffer, texel, 0).r;
#endif
    color = vec4(clamp(lit, 0.0, 1.0), 1.0);
}

#endif
