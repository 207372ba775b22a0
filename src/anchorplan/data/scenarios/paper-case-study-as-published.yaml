# The paper's Section V case study with the unstated choices that reproduce its Tables IV-V best
# among those its text allows (docs/paper-reproduction.md; `python examples/paper_reproduction.py`).
# With Nelder-Mead 20 of the 54 F(0.6 m) cells lie within the paper's printed limits (bundled
# paper-case-study: 12); none of the four findings of Sec. V-B is reproduced as a whole.
# Everything not commented here is the bundled paper-case-study's, for the reasons in docs/case-study.md.
name: paper-case-study-as-published
description: >-
  The paper's Section V as its text reads most plausibly: 15 x 15 x 3 m room, 216 tag points on a
  6 x 6 x 6 grid from wall to wall, configurations 1 and 2 x N = 4..12 x DecaWave, BeSpoon,
  Ubisense x 100 repeats, Nelder-Mead started from the anchors' centroid, unbounded.
domain:
  size: [15.0, 15.0, 3.0]     # "The size is equal to 15 x 15 x 3 m^3 according to a parallelepiped shape."
# "the localization domain was discretized into 216 equally distributed tag points": the domain
# itself, edge to edge (MATLAB's linspace(0, 15, 6)): x, y in 0, 3, ..., 15 m; z in 0, 0.6, ..., 3 m.
tag_region:
  counts: [6, 6, 6]
  layout: inclusive
arrangements:
  # "the first four anchors available (A1-A4) occupy a single plane of the domain (xz, y = 0 m);
  # increasing the number of anchors up to 8 also the plane yz, x = 15 m will be totally occupied"
  - strategy: configuration-1
    options:
      heights: [0.75, 2.25]
  # "the four anchors are arranged in the middle of each plane. Increasing the number of anchors up
  # to 12, all the corners of the localization domain will be progressively occupied." Heights
  # alternate as in paper-case-study: the study finds no reading of Fig. 12 that fits better.
  - strategy: configuration-2
    options:
      centre_heights: [2.25, 0.75, 2.25, 0.75]
      corner_heights: [0.0, 3.0]
anchors:
  minimum: 4                  # "since it is an unconstrained 3-D localization problem, the minimum number of available anchors is 4"
  maximum: 12                 # "Maximum Number of Available Anchors: It is equal to 12."
target:
  error_thresholds: [0.6]     # "Tables IV and V show a performance comparison ... considering an error threshold of 60 cm"
  coverage: 0.9
  cdf_thresholds: [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]   # "error thresholds from 0.1 to 1 m were considered"
  confidence_limits: greenwood
# "the A values are 10, 10, and 15 cm, respectively"; sigma: the presets (the paper's Fig. 10 values are not in its text)
devices: [decawave-trek1000, bespoon, ubisense]
simulation:
  repeats: [100]              # "Number of Repeated Measurements: It is fixed at 100"
  # "100 repeated ranging measurements ... the same number of estimated tag positions is obtained.
  # The localization error is then computed on the mean position value"
  fusion: [mean-position]
  solvers: [nelder-mead]      # "The Nelder-Mead Simplex algorithm [13] is adopted in this experimental campaign"
  # "The outcome of the Gaussian random variable is the perturbed range (r_pert) for each couple anchor-tag"
  bias_mode: per-pair
  # The start is not stated; the anchors' centroid is the usual x0 of MATLAB's fminsearch, and of
  # the starts tried it fits the tables best with Nelder-Mead (docs/paper-reproduction.md).
  start: centroid
  bounded: false              # "an unconstrained 3-D localization problem"
seed: 20230915
