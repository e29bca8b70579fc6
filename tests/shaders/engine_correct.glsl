#version 330 core
// A correct SSAO pass in the engine contract, written for the project's tests: it declares
// the inputs it reads by the contract's names (eye position, view normal, projection,
// screen size, radius, rays and their count) and one the contract does not know.

uniform sampler2D EyePosition;
uniform sampler2D ViewNormal;
uniform mat4 Projection;
uniform vec2 ScreenSize;
uniform float Radius;
uniform vec3 Rays[128];
uniform int RayCount;
uniform float Strength;  // not the contract's: it stays zero (and is not read)

out vec4 ao;

void main() {
    vec2 uv = gl_FragCoord.xy / ScreenSize;
    vec3 p = texture(EyePosition, uv).xyz;
    if (p.z == 0.0) {
        ao = vec4(1.0);
        return;
    }
    vec3 n = normalize(texture(ViewNormal, uv).xyz);
    vec3 helper = abs(n.x) < 0.9 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    vec3 t = normalize(helper - n * dot(helper, n));
    vec3 b = cross(n, t);
    float open = 0.0;
    float total = 0.0;
    for (int i = 0; i < RayCount; i++) {
        vec3 d = mat3(t, b, n) * Rays[i];
        float w = max(dot(d, n), 0.0);
        vec3 s = p + Radius * d;
        vec4 clip = Projection * vec4(s, 1.0);
        ivec2 texel = ivec2(floor((clip.xy / clip.w * 0.5 + 0.5) * ScreenSize));
        texel = clamp(texel, ivec2(0), ivec2(ScreenSize) - 1);
        float stored = texelFetch(EyePosition, texel, 0).z;
        total += w;
        if (!(stored != 0.0 && stored > s.z)) open += w;
    }
    ao = vec4(vec3(total > 0.0 ? open / total : 1.0), 1.0);
}
