// Included by the fragment stage of both object passes (gbuffer, forward): the surface's
// diffuse colour, linear. The material's colour times the vertex colour times its
// base-colour texture, sampled per pixel with the sampler its file names; the texture's
// format (SRGB8_ALPHA8) decodes the sRGB-encoded texels to linear before filtering, as
// glTF specifies. An object without a texture samples a white texel (exactly 1).
uniform vec3 diffuse;
uniform sampler2D base_color;

in vec2 v_uv;
in vec3 v_color;

// Rounded to the 8 bits the g-buffer's diffuse target keeps, here, in both passes: left to
// the target's own conversion, a value on a rounding tie (0.9 * 255 is 229.5 in float32)
// would round one way there and another way in the forward pass.
vec3 surface_diffuse() {
    vec3 color = clamp(diffuse * v_color * texture(base_color, v_uv).rgb, 0.0, 1.0);
    return floor(color * 255.0 + 0.5) / 255.0;
}
