// Included by the passes that project points of a pixel's normal-oriented frame
// (hemisphere: its rays, kernel: its offsets), after they declare projection_xy and radius.
// A sample s = p + radius (T r.x + B r.y + N r.z) is linear in the local point r, and so
// are its clip x, y (clip w = -s.z): projecting the basis once per pixel leaves three
// multiply-adds per quantity per sample. Their CPU twins compute the same expressions in
// the same order.

struct SampleBasis {
    float pz;  // eye z of p
    vec2 cp;   // clip x, y of p
    vec2 ct;   // of radius T, radius B, radius N
    vec2 cb;
    vec2 cn;
    vec3 zs;   // eye z of radius (T, B, N)
};

SampleBasis sample_basis(vec3 p, vec3 t, vec3 bt, vec3 n) {
    SampleBasis b;
    vec4 P = projection_xy;
    b.pz = p.z;
    b.cp = vec2(P.x * p.x + P.y * p.z, P.z * p.y + P.w * p.z);
    b.ct = radius * vec2(P.x * t.x + P.y * t.z, P.z * t.y + P.w * t.z);
    b.cb = radius * vec2(P.x * bt.x + P.y * bt.z, P.z * bt.y + P.w * bt.z);
    b.cn = radius * vec2(P.x * n.x + P.y * n.z, P.z * n.y + P.w * n.z);
    b.zs = radius * vec3(t.z, bt.z, n.z);
    return b;
}

// The eye z of the sample of local point r.
float sample_z(SampleBasis b, vec3 r) {
    return b.pz + (b.zs.x * r.x + b.zs.y * r.y + b.zs.z * r.z);
}

// The clip x, y of the sample of local point r.
vec2 sample_clip_xy(SampleBasis b, vec3 r) {
    return b.cp + (b.ct * r.x + b.cb * r.y + b.cn * r.z);
}
