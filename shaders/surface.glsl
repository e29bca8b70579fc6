// Included by the fragment stage of both object passes (gbuffer, forward): the surface's
// diffuse colour, linear, and its normal. The material's colour times the vertex colour
// times its base-colour texture, sampled per pixel with the sampler its file names; the
// texture's format (SRGB8_ALPHA8) decodes the sRGB-encoded texels to linear before
// filtering, as glTF specifies. An object without a texture samples a white texel
// (exactly 1). With ALPHA_TEST defined (a scene with an alpha-masked material), a fragment
// whose alpha (the texture's times the material's factor) is below `alpha_cutoff` is
// dropped: 0 for an opaque material, which drops nothing. With NORMAL_MAP defined (a scene
// with a normal-mapped material, its normal maps read), an object whose `normal_scale` is
// not 0 has its normal bent by its tangent-space normal map (glTF's convention: +x along
// increasing u, +y along increasing v, the map's xy scaled by `normal_scale`).
uniform vec3 diffuse;
uniform sampler2D base_color;
uniform float alpha_factor;
uniform float alpha_cutoff;
uniform bool flip_back_faces;

in vec2 v_uv;
in vec3 v_color;
in vec4 v_tangent;
#if defined NORMAL_MAP
uniform sampler2D normal_map;
uniform float normal_scale;  // 0: the object has no normal map
#endif

// Rounded to the 8 bits the g-buffer's diffuse target keeps, here, in both passes: left to
// the target's own conversion, a value on a rounding tie (0.9 * 255 is 229.5 in float32)
// would round one way there and another way in the forward pass.
vec3 surface_diffuse() {
    vec4 texel = texture(base_color, v_uv);
#if defined ALPHA_TEST
    if (texel.a * alpha_factor < alpha_cutoff) {
        discard;
    }
#endif
    vec3 color = clamp(diffuse * v_color * texel.rgb, 0.0, 1.0);
    return floor(color * 255.0 + 0.5) / 255.0;
}

// The interpolated normal, unit (zero stays zero: unit_normal.glsl), bent by the normal
// map, and turned toward the viewer on a back face when the material is double-sided
// (Material.back_faces "flip"; the bent normal turns with its whole frame, as three.js and
// Blender do).
vec3 surface_normal(vec3 interpolated) {
    vec3 n = unit_normal(interpolated);
#if defined NORMAL_MAP
    float along = dot(v_tangent.xyz, n);
    vec3 t = v_tangent.xyz - n * along;
    if (normal_scale != 0.0 && dot(t, t) > 0.0 && dot(n, n) > 0.0) {
        t = normalize(t);
        vec3 b = cross(n, t) * (v_tangent.w < 0.0 ? -1.0 : 1.0);
        vec3 m = texture(normal_map, v_uv).xyz * 2.0 - 1.0;
        m.xy *= normal_scale;
        n = unit_normal(t * m.x + b * m.y + n * m.z);
    }
#endif
    return flip_back_faces && !gl_FrontFacing ? -n : n;
}
