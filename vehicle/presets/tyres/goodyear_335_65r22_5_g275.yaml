description: PAC2002 pure-slip lateral and aligning coefficients of a heavy truck tyre (Goodyear 335/65R22.5 G275 MSA, 60 psi).
fnomin_n: {value: 21674, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
unloaded_radius_m: {value: 0.4987, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pcy1: {value: 1.2742, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pdy1: {value: -0.73151, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pdy2: {value: 0.10076, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pey1: {value: 0.069355, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pey2: {value: -0.045834, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pky1: {value: -12.265, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pky2: {value: 2.3291, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
phy1: {value: 4.1814e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
pvy1: {value: 7.8979e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qbz1: {value: 10.231, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qbz2: {value: -2.8746, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qbz3: {value: -9.9609, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qbz9: {value: 0.5, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qcz1: {value: 1.4, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qdz1: {value: 0.079179, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qdz2: {value: -0.024616, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qdz6: {value: -2.2134e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qdz7: {value: -1.0696e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qez1: {value: -0.20626, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qez2: {value: -0.58411, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qez3: {value: -3.2451, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qez4: {value: 0.45327, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qhz1: {value: 1.2666e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
qhz2: {value: -6.9367e-3, source: "Project Chrono PAC2002 data, Goodyear 335/65R22.5 G275 MSA 60 psi, as quoted in DESIGN.md section 4"}
fz_min_n: {value: 10752, source: "Project Chrono PAC2002 data (DESIGN.md section 4): lower end of the load range of the fit"}
fz_max_n: {value: 30578, source: "Project Chrono PAC2002 data (DESIGN.md section 4): upper end of the load range of the fit"}
pky3: {value: 0.39846, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qbz4: {value: 0.58091, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qbz5: {value: -0.52975, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qdz3: {value: -0.031977, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qdz4: {value: 0.13990, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qdz8: {value: -0.017916, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qdz9: {value: 0.023003, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qez5: {value: 7.8689, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qhz3: {value: 0.090016, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
qhz4: {value: 0.16710, source: "Project Chrono PAC2002 data (DESIGN.md section 4); camber term, unused at zero camber"}
pey3: {value: 0.0, source: "not in the coefficient excerpt of DESIGN.md section 4; set to 0 (PAC2002 term absent)"}
phy2: {value: 0.0, source: "not in the coefficient excerpt of DESIGN.md section 4; set to 0 (PAC2002 term absent)"}
pvy2: {value: 0.0, source: "not in the coefficient excerpt of DESIGN.md section 4; set to 0 (PAC2002 term absent)"}
qbz10: {value: 0.0, source: "not in the coefficient excerpt of DESIGN.md section 4; set to 0 (PAC2002 term absent)"}
