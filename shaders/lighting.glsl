// Included by the passes that light a surface (final, forward): the lit colour of one
// surface point, Lambert or Blinn-Phong per material, with an ambient term. Both passes
// call it with the same values (the forward pass with the g-buffer's own rounding of the
// diffuse colour), so that they give the same picture.
uniform float ambient;
uniform vec4 light_vectors[MAX_LIGHTS];  // eye space: w = 0 direction to the light, w = 1 position
uniform vec3 light_colors[MAX_LIGHTS];   // colour times intensity

// params: x 0 Lambert, 1 Blinn-Phong; y specular; z shininess
vec3 shade(vec3 position, vec3 n, vec3 albedo, vec3 params) {
    vec3 view_dir = normalize(-position);
    vec3 lit = ambient * albedo;
    for (int i = 0; i < LIGHT_COUNT; ++i) {  // a define: one program per light count
        vec3 l = light_vectors[i].w == 0.0 ? light_vectors[i].xyz
                                           : normalize(light_vectors[i].xyz - position);
        float lambert = max(dot(n, l), 0.0);
        lit += light_colors[i] * albedo * lambert;
        if (params.x > 0.5 && lambert > 0.0) {
            vec3 h = normalize(l + view_dir);
            lit += light_colors[i] * params.y * pow(max(dot(n, h), 0.0), params.z);
        }
    }
    return lit;
}
