#!/usr/bin/env python3
"""Writes cases/*.toml, the thesis' DEM runs, one file each (run: python3 scripts/make_cases.py).

The files are committed; this script keeps their shared settings in one place. Every number
carries its source in the thesis (Shirsath 2015, ../shared/reference/thesis.txt); where the
text is silent or contradicts itself the comment says what we chose.
"""
import pathlib

OUT = pathlib.Path(__file__).resolve().parent.parent / "cases"

GLASS_CONTACTS = """[[contact]]           # {src}
species_a = "*"
species_b = "*"
kn = 1000
en = 0.96
et = 0.33
mu = {mu_pp}

[[wall_contact]]
species = "*"
wall = "*"
kn = 1000
en = 0.96
et = 0.33
mu = {mu_pw}
"""


def species(name, density, fixed=False, diameter=0.003):
    s = f'[[species]]\nname = "{name}"\ndiameter = {diameter}\ndensity = {density}\n'
    return s + ("fixed = true\n" if fixed else "")


def write(name, header, body):
    text = "".join("# " + line + "\n" if line else "#\n" for line in header.strip("\n").split("\n"))
    text += "# Written by scripts/make_cases.py; keys in docs/dem.md.\n\n" + body
    (OUT / f"{name}.toml").write_text(text)


def common(incline, rpm, z_axis, duration=6.0):
    return f"""[dem]
dt = 2.5e-6       # Tables 3.1, 5.1, 6.1
duration = {duration}    # "total simulation time", same tables

[frame]
inclination_deg = {incline}
omega_rpm = {rpm}
z_axis = {z_axis}

[output]
snapshot_interval = 0.01
checkpoint_interval = 0.5

"""


def chapter3():
    for incline in (30, 40):
        for rpm in (0, 4, 8, 16):
            header = f"""Chapter 3 (§3.2, Table 3.1): monodisperse glass down the rectangular chute at {incline} deg,
{rpm} rpm (§3.5 studies 30 and 40 deg at 0, 4, 8 and 16 rpm).
Mass rate: Table 3.1 says 3.2 kg/s, the text of §3.2 ("Simulation settings") 1.6 kg/s,
"equal to the mass flow rate of our previous experiments (chapter 2)"; we use the text's.
Sluice parallel to the base, 0.045 m high (§3.2, Fig. 3.3).
Rotation axis: 0.035 m upstream of the measurement origin (§3.2), which lies where model and
experiment first agree, about 0.2 m from the inlet by the text: z_axis = 0.165 m."""
            body = common(incline, rpm, 0.165)
            body += """[chute]
shape = "rectangular"
length = 0.9          # Table 3.1
width = 0.08
side_height = 0.045   # Table 3.1 "height of chute"

[inflow]
mass_rate = 1.6       # §3.2 text (Table 3.1: 3.2)
sluice_height = 0.045
direction = "base"

[outflow]
burden_depth = 1.6

"""
            body += species("glass", 2550) + "\n"
            body += GLASS_CONTACTS.format(src="Table 3.1", mu_pp=0.10, mu_pw=0.22)
            write(f"ch3_rect_{incline}deg_{rpm}rpm", header, body)


def chapter4():
    for rpm in (0, 8, 16, 24):
        header = f"""Chapter 4 (§4.4): the PTV cross-validation runs, glass down the rectangular chute at
30 deg, {rpm} rpm (0, 8, 16, 24 rpm), 3.2 kg/s (§4.1). Settings as §3.2 (Table 3.1) except
the feed: particles enter parallel to gravity (§4.4, Fig. 4.4), from a sluice 0.045 m long
whose top is 0.045 m above the base at the inlet. The side walls: Table 3.1's 0.045 m is low
for 3.2 kg/s, and the rig's chute is deeper; we take 0.09 m (Table 6.1's height).
Rotation axis as chapter 3 (the same rig): z_axis = 0.165 m."""
        body = common(30, rpm, 0.165)
        body += """[chute]
shape = "rectangular"
length = 0.9
width = 0.08
side_height = 0.09

[inflow]
mass_rate = 3.2       # §4.1
sluice_height = 0.045
sluice_length = 0.045
direction = "gravity" # §4.4

[outflow]
burden_depth = 1.6

"""
        body += species("glass", 2550) + "\n"
        body += GLASS_CONTACTS.format(src="Table 3.1", mu_pp=0.10, mu_pw=0.22)
        write(f"ch4_rect_30deg_{rpm}rpm", header, body)


def chapter5():
    for base, db in (("smooth", None), ("db1.5", 0.0015), ("db3", 0.003), ("db6", 0.006)):
        for rpm in (0, 4, 8, 16):
            rough = f"rough base of fixed {db * 1000:g} mm beads" if db else "smooth base"
            header = f"""Chapter 5 (§5.3, Table 5.1): glass down the semi-cylindrical chute (D = 0.14 m) at 30 deg,
{rpm} rpm, {rough} (§5.3, Fig. 5.2), 3.2 kg/s.
Smooth side walls stand above the half cylinder (§5.3); their height is not given: 0.07 m.
The beads meet the flowing glass with the glass–glass law and the smooth wall's friction
(§5.3), which the case reader sets when no [[contact]] names them.
Rotation axis: the hopper stands on it and feeds the chute's first 0.1 m (§5.3); the axis
crosses the base at the sluice, z_axis = 0.05 m, and the thesis' z = 0 is 0.1 m downstream of
it (z = 0.15 m here)."""
            body = common(30, rpm, 0.05)
            body += f"""[chute]
shape = "semi_cylindrical"
length = 0.9          # Table 5.1
diameter = 0.14
side_height = 0.07
"""
            if db:
                body += 'rough_species = "base"\n'
            body += """
[inflow]
mass_rate = 3.2       # Table 5.1
sluice_height = 0.045
direction = "base"

[outflow]
burden_depth = 1.6

"""
            body += species("glass", 2550) + "\n"
            if db:
                body += species("base", 2550, fixed=True, diameter=db) + "\n"
            body += GLASS_CONTACTS.format(src="Table 5.1", mu_pp=0.10, mu_pw=0.22).replace(
                'species_a = "*"\nspecies_b = "*"', 'species_a = "glass"\nspecies_b = "glass"')
            write(f"ch5_semi_{base}_{rpm}rpm", header, body)


def chapter6():
    variants = [
        ("base", "the common base case (Table 6.1)", {}),
        ("incline40", "§6.4: inclination 40 deg instead of 30", {"incline": 40}),
        ("q4", "§6.5: feed 4 kg/s instead of 2", {"rate": 4.0}),
        ("ratio6", "§6.6: density ratio 6 (5400 and 900 kg/m3) instead of 3", {"heavy": 5400}),
        ("rough", "§6.7: rough chute, 3 mm beads fixed in a square pattern on the walls",
         {"rough": True}),
        ("rough_divider", "§6.7: rough chute with a rough dividing wall on the centre plane",
         {"rough": True, "divider": True}),
    ]
    for name, what, v in variants:
        for rpm in (0, 32):
            header = f"""Chapter 6 (§6.2, Table 6.1): a binary density mixture of glass and plastic beads (3 mm)
down the rectangular chute, {rpm} rpm (0 and 32 rpm); {what}.
The mixture's fractions are not given: half of each by number (= by volume, same size).
Rotation axis: "the intersection of the chute bottom wall with the rotation axis" is where H
is measured from (§6.2); its position along the chute is not given: at the inlet, z_axis = 0.
Landing radii on the burden surface H = 1.6 m below it (§6.2, eq. 6.1-6.7) are in RUN.h5."""
            body = common(v.get("incline", 30), rpm, 0.0)
            body += """[chute]
shape = "rectangular"
length = 0.9          # Table 6.1
width = 0.08
side_height = 0.09
"""
            if v.get("divider"):
                body += "divider = true\n"
            if v.get("rough"):
                body += 'rough_species = "base"\nrough_sides = true\n'
            if v.get("divider") and v.get("rough"):
                body += "rough_divider = true\n"
            body += f"""
[inflow]
mass_rate = {v.get("rate", 2.0)}       # Table 6.1: 2 kg/s
sluice_height = 0.045
direction = "base"

[[inflow.feed]]
species = "glass"
fraction = 0.5

[[inflow.feed]]
species = "plastic"
fraction = 0.5

[outflow]
burden_depth = 1.6    # §6.2

"""
            body += species("glass", v.get("heavy", 2700)) + "\n" + species("plastic", 900) + "\n"
            if v.get("rough"):
                body += species("base", 2700, fixed=True) + "\n"
            body += GLASS_CONTACTS.format(src="Table 6.1", mu_pp=0.3, mu_pw=0.3)
            write(f"ch6_binary_{name}_{rpm}rpm", header, body)


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    for old in OUT.glob("*.toml"):
        old.unlink()
    chapter3()
    chapter4()
    chapter5()
    chapter6()
    print(f"{len(list(OUT.glob('*.toml')))} cases in {OUT}")
