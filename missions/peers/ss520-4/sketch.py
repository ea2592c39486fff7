#!/usr/bin/env python3
"""An independent, deliberately simple re-implementation of the peer's SS-520-4 example.

Written for vsb's comparison with OpenTsiolkovsky (docs/sources/opentsiolkovsky-ss520-4.md), not
from either program's code: fixed-step RK4 (0.01 s) in an Earth-centred inertial frame, a rotating
WGS-84 Earth with J2 gravity, the U.S. Standard Atmosphere 1976 to 86 km (seven layers in
geopotential altitude; exponential above), the peer's input tables of this directory, thrust
F = max(F_vac - A_e p, 0) along the attitude programme (geodetic local frame), mass flow
F_vac / (Isp g0), drag along the air-relative velocity.

Its main switch is the peer's default free-flight mode: `--ballistic` flies every unpowered phase
(the coasts of the upper stack and the spent stages) with drag deceleration q / beta,
beta = 100 kg/m2 (OpenTsiolkovsky src/config/mod.rs: `free_flight` defaults to "ballistic",
`ballistic_coefficient_kg_m2` to 100); without it drag is CA(M) q S / m in every phase, which is
vsb's model. Run both to see which of the two the peer's published numbers follow:

    python3 missions/peers/ss520-4/sketch.py
    python3 missions/peers/ss520-4/sketch.py --ballistic
    python3 missions/peers/ss520-4/sketch.py --geocentric

`--geocentric` measures the attitude programme's elevation and azimuth in the geocentric local
frame instead of the geodetic one (vsb's attitude-table steering did so on WGS-84 until the
steering frame was made geodetic there; the source note has both runs).

Heights are measured above the ellipsoid (a small-flattening approximation, good to ~10 m here);
no normal force, no wind. It is a cross-check of magnitudes, not a reference to test against.
"""
import math
import sys

G0 = 9.80665  # standard gravity, m/s2
MU = 3.986004418e14  # WGS-84 GM, m3/s2
A_E = 6378137.0  # WGS-84 semi-major axis, m
F_E = 1.0 / 298.257223563  # WGS-84 flattening
E2 = F_E * (2.0 - F_E)
J2 = 1.08262668e-3  # -sqrt(5) x EGM96 C20 (the peer's gravity)
OMEGA = 7.292115e-5  # Earth rotation, rad/s
BETA = 100.0  # the peer's default ballistic coefficient, kg/m2
GEOCENTRIC = "--geocentric" in sys.argv
T_LAST_BURNOUT = 31.7 + 138.3 + 23.4 + 66.3 + 25.6  # s, from the peer's stage times


def interp(xs, ys, x):
    if x <= xs[0]:
        return ys[0]
    if x >= xs[-1]:
        return ys[-1]
    for i in range(len(xs) - 1):
        if xs[i] <= x <= xs[i + 1]:
            return ys[i] + (ys[i + 1] - ys[i]) * (x - xs[i]) / (xs[i + 1] - xs[i])
    return ys[-1]


# U.S. Standard Atmosphere 1976, 0-86 km: base geopotential height m, lapse K/m
LAYERS = [(0.0, -0.0065), (11000.0, 0.0), (20000.0, 0.001), (32000.0, 0.0028),
          (47000.0, 0.0), (51000.0, -0.0028), (71000.0, -0.002), (84852.0, 0.0)]


def atmosphere(z):
    """(density kg/m3, pressure Pa, speed of sound m/s) at geometric height z."""
    r0 = 6356766.0
    h = r0 * z / (r0 + z)
    t, p = 288.15, 101325.0
    gmr = G0 * 0.0289644 / 8.31432
    if h < 0.0:
        h = 0.0
    for i, (hb, lapse) in enumerate(LAYERS):
        top = LAYERS[i + 1][0] if i + 1 < len(LAYERS) else 1e12
        dh = min(h, top) - hb
        if lapse == 0.0:
            p_top = p * math.exp(-gmr * dh / t)
            t_top = t
        else:
            t_top = t + lapse * dh
            p_top = p * (t_top / t) ** (-gmr / lapse)
        if h <= top:
            t, p = t_top, p_top
            break
        t, p = t_top, p_top
    rho = p * 0.0289644 / (8.31432 * t)
    if z > 86000.0:  # exponential tail, immaterial to every number compared
        rho86, p86 = atmosphere(86000.0)[:2]
        rho = rho86 * math.exp(-(z - 86000.0) / 6000.0)
        p = p86 * math.exp(-(z - 86000.0) / 6000.0)
    return rho, p, math.sqrt(1.4 * 287.053 * t)


def geodetic_to_ecef(lat, lon, h):
    n = A_E / math.sqrt(1.0 - E2 * math.sin(lat) ** 2)
    return [(n + h) * math.cos(lat) * math.cos(lon), (n + h) * math.cos(lat) * math.sin(lon),
            (n * (1.0 - E2) + h) * math.sin(lat)]


def ecef_to_geodetic(r):
    x, y, z = r
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - E2))
    for _ in range(5):
        n = A_E / math.sqrt(1.0 - E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - n
        lat = math.atan2(z, p * (1.0 - E2 * n / (n + h)))
    n = A_E / math.sqrt(1.0 - E2 * math.sin(lat) ** 2)
    return lat, math.atan2(y, x), p / math.cos(lat) - n


def gravity(r):
    x, y, z = r
    rr = math.sqrt(x * x + y * y + z * z)
    k = 1.5 * J2 * (A_E / rr) ** 2
    s = 5.0 * (z / rr) ** 2
    c = -MU / rr ** 3
    return [c * x * (1 + k * (1 - s)), c * y * (1 + k * (1 - s)), c * z * (1 + k * (3 - s))]


def rot(r, t):
    """ECI -> ECEF (frames coincide at t = 0)."""
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    return [c * r[0] + s * r[1], -s * r[0] + c * r[1], r[2]]


def unrot(v, t):
    c, s = math.cos(OMEGA * t), math.sin(OMEGA * t)
    return [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]


def ned_dir(lat, lon, el, az):
    """ECEF unit vector at elevation el, azimuth az in the local frame of latitude lat."""
    n = [-math.sin(lat) * math.cos(lon), -math.sin(lat) * math.sin(lon), math.cos(lat)]
    e = [-math.sin(lon), math.cos(lon), 0.0]
    u = [math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)]
    ce = math.cos(el)
    return [ce * math.cos(az) * n[i] + ce * math.sin(az) * e[i] + math.sin(el) * u[i]
            for i in range(3)]


def table(name, col=1):
    rows = []
    with open(__file__.rsplit("/", 1)[0] + "/" + name) as f:
        for line in f.read().split("\n")[1:]:
            if line.strip():
                vals = [float(v) for v in line.split(",")]
                rows.append((vals[0], vals[col]))
    return [r[0] for r in rows], [r[1] for r in rows]


CA = table("SS520-4-1_CD.csv")
ELEV = table("SS520-4-1_attitude.csv", 2)
# (mass alone kg, thrust table, Isp s, exit area m2, diameter m, burn start, burn end, separation)
STAGES = [
    (2200.0, table("SS520-4-1_thrust.csv"), 190.0, 0.1964, 0.52, 0.0, 33.0, 31.7),
    (510.0, table("SS520-4-2_thrust.csv"), 264.8, 0.07854, 0.1, 138.3, 161.7, 228.0),
    (86.0, table("SS520-4-3_thrust.csv"), 264.8, 0.01963, 0.1, 0.0, 25.6, 1e9),
]
LAT0, LON0, H0 = math.radians(31.251808), math.radians(131.078999), 267.0
AZ = math.radians(99.0)


def accel(t, y, k, t_stage, ballistic, powered):
    r, v, m = y[0:3], y[3:6], y[6]
    mass_alone, thrust, isp, ae, d, b0, b1, sep = STAGES[k]
    st = t - t_stage
    recf = rot(r, t)
    lat, lon, h = ecef_to_geodetic(recf)
    rho, p, a = atmosphere(max(h, 0.0))
    f_vac = interp(*thrust, st) if powered and b0 <= st < min(b1, sep) else 0.0
    f = max(f_vac - ae * p, 0.0)
    el = math.radians(interp(*ELEV, t))
    if GEOCENTRIC:  # the local frame of the geocentric latitude instead
        lat = math.atan2(recf[2], math.hypot(recf[0], recf[1]))
    b = unrot(ned_dir(lat, lon, el, AZ), t)
    # air-relative velocity in ECI: v - omega x r
    va = [v[0] + OMEGA * r[1], v[1] - OMEGA * r[0], v[2]]
    s = math.sqrt(sum(x * x for x in va))
    q = 0.5 * rho * s * s
    if f_vac == 0.0 and ballistic:
        dacc = q / BETA
    else:
        dacc = interp(*CA, s / a) * q * math.pi / 4.0 * d * d / m
    g = gravity(r)
    acc = [g[i] + f * b[i] / m - (dacc * va[i] / s if s > 0 else 0.0) for i in range(3)]
    return acc, f_vac / (isp * G0), q, h


def fly(y, t, k, t_stage, ballistic, powered, t_end, log):
    dt = 0.01
    best = {"apogee": (-1e30, 0), "maxq": (0, 0)}
    while t < t_end:
        def deriv(tt, yy):
            acc, mdot, _, _ = accel(tt, yy, k, t_stage, ballistic, powered)
            return yy[3:6] + acc + [-mdot]
        k1 = deriv(t, y)
        k2 = deriv(t + dt / 2, [y[i] + dt / 2 * k1[i] for i in range(7)])
        k3 = deriv(t + dt / 2, [y[i] + dt / 2 * k2[i] for i in range(7)])
        k4 = deriv(t + dt, [y[i] + dt * k3[i] for i in range(7)])
        y_new = [y[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(7)]
        t_new = round(t + dt, 9)
        _, _, q, h = accel(t_new, y_new, k, t_stage, ballistic, powered)
        if q > best["maxq"][0] and powered and t_new <= T_LAST_BURNOUT:
            best["maxq"] = (q, t_new)
        if h > best["apogee"][0]:
            best["apogee"] = (h, t_new)
        if h < 0.0 and t_new > 1.0:
            lat, lon, _ = ecef_to_geodetic(rot(y_new[0:3], t_new))
            return y_new, t_new, best, (t_new, math.degrees(lat), math.degrees(lon))
        y, t = y_new, t_new
        if powered and k < 2 and t - t_stage >= STAGES[k][7] - 1e-9:
            log(k, t, y, best)
            upper = sum(s[0] for s in STAGES[k + 1:])
            spent = [*y[0:6], y[6] - upper]
            _, _, _, impact = fly(spent, t, k, t_stage, ballistic, False, 4000.0, lambda *a: None)
            print("  stage %d: separation %.1f s, %.3f kg; impact T+%.2f s at %.5f N %.5f E"
                  % (k + 1, t, spent[6], *impact))
            y = [*y[0:6], upper]
            k += 1
            t_stage = t
    return y, t, best, None


def main():
    ballistic = "--ballistic" in sys.argv
    print("coasts: %s; attitude frame: %s" % (
        "ballistic, beta = 100 kg/m2 (the peer's default)" if ballistic else "CA(M) q S, as vsb",
        "geocentric" if GEOCENTRIC else "geodetic"))
    r0 = geodetic_to_ecef(LAT0, LON0, H0)
    v0 = [-OMEGA * r0[1], OMEGA * r0[0], 0.0]
    y = [*r0, *v0, sum(s[0] for s in STAGES)]
    _, t, best, impact = fly(y, 0.0, 0, 0.0, ballistic, True, 4000.0, lambda *a: None)
    print("  max q %.3f kPa at %.2f s" % (best["maxq"][0] / 1e3, best["maxq"][1]))
    print("  apogee %.2f km at %.2f s" % (best["apogee"][0] / 1e3, best["apogee"][1]))
    if impact:
        print("  vehicle impact T+%.2f s at %.5f N %.5f E" % impact)


if __name__ == "__main__":
    main()
