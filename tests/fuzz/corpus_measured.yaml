# Fuzz cases that failed on 63b9dba (a traceback, a silent acceptance, an allocation of gigabytes or
# an unhelpful message), plus the precise errors their fixes must keep (why: 'kept: ...').
# files: name → text (name.b64: base64 bytes); args: the command line, {dir} = the case folder;
# exit: the expected exit code; expect: fragments of the error line (exit 2) or of stdout (exit 0).
cases:
- id: true-distance-1e9
  why: 'MemoryError: 5-m bins up to 1e9 m'
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0623,A1
      2,2.0749,A1
      2,2.0007,A1
      2,2.0423,A1
      4,4.0206,A1
      4,4.0448,A1
      4,4.0113,A1
      4,4.0506,A1
      7,7.0489,A1
      7,7.0409,A1
      7,7.0186,A1
      7,7.0381,A1
      2,2.0173,A2
      2,2.0093,A2
      2,2.0567,A2
      2,2.0167,A2
      4,4.0851,A2
      4,4.0715,A2
      4,3.9901,A2
      4,4.0582,A2
      7,7.0169,A2
      7,7.0510,A2
      7,7.0513,A2
      7,6.9903,A2
      1000000000,1000000000.05,A1
  args: &id001
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  exit: 2
  expect:
  - row 26, column 'true_distance'
  - ±1000
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: range-1e9
  why: a corrupt 1e9 m range was fitted
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0430,A1
      2,2.0423,A1
      2,2.0789,A1
      2,2.0146,A1
      4,1e9,A1
      4,4.0170,A1
      4,4.0401,A1
      4,4.0248,A1
      7,7.0935,A1
      7,7.0670,A1
      7,7.1230,A1
      7,7.0693,A1
      2,2.0753,A2
      2,2.0752,A2
      2,2.0318,A2
      2,2.0479,A2
      4,4.0905,A2
      4,4.0381,A2
      4,4.0557,A2
      4,4.0494,A2
      7,7.0683,A2
      7,7.0391,A2
      7,7.0454,A2
      7,7.0573,A2
  args: *id001
  exit: 2
  expect:
  - row 6, column 'range'
  - plausible span
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: exact-ranges
  why: ZeroDivisionError in _sample_size.py
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0000,A1
      2,2.0000,A1
      2,2.0000,A1
      2,2.0000,A1
      4,4.0000,A1
      4,4.0000,A1
      4,4.0000,A1
      4,4.0000,A1
      7,7.0000,A1
      7,7.0000,A1
      7,7.0000,A1
      7,7.0000,A1
      2,2.0000,A2
      2,2.0000,A2
      2,2.0000,A2
      2,2.0000,A2
      4,4.0000,A2
      4,4.0000,A2
      4,4.0000,A2
      4,4.0000,A2
      7,7.0000,A2
      7,7.0000,A2
      7,7.0000,A2
      7,7.0000,A2
  args: *id001
  exit: 2
  expect:
  - column 'range'
  - σ = 0
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--bins=0,nan
  why: pydantic ValidationError traceback
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --bins
  - 0,nan
  exit: 2
  expect:
  - '--bins = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--outlier-threshold=0
  why: ValueError traceback
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --outlier-threshold
  - '0'
  exit: 2
  expect:
  - '--outlier-threshold = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--seed=-1
  why: numpy ValueError traceback
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --seed
  - '-1'
  exit: 2
  expect:
  - '--seed = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--max-samples=1000000000
  why: 7.5 GiB allocated
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --max-samples
  - '1000000000'
  exit: 2
  expect:
  - '--max-samples = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--tolerance=-1
  why: accepted
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --tolerance
  - '-1'
  exit: 2
  expect:
  - '--tolerance = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--bias-tolerance=nan
  why: accepted
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --bias-tolerance
  - nan
  exit: 2
  expect:
  - '--bias-tolerance = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: option--repeats-per-point=0
  why: ValueError traceback
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --repeats-per-point
  - '0'
  exit: 2
  expect:
  - '--repeats-per-point = '
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: out-is-a-directory
  why: IsADirectoryError traceback (now refused by the guard)
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0259,A1
      2,2.0103,A1
      2,2.0425,A1
      2,2.0626,A1
      4,4.0841,A1
      4,4.0533,A1
      4,4.0334,A1
      4,4.0265,A1
      7,7.0725,A1
      7,7.0990,A1
      7,7.0582,A1
      7,7.0130,A1
      2,2.0213,A2
      2,2.0980,A2
      2,2.0561,A2
      2,1.9980,A2
      4,4.0475,A2
      4,4.0151,A2
      4,4.0311,A2
      4,4.0354,A2
      7,7.0286,A2
      7,7.0666,A2
      7,7.0481,A2
      7,7.0323,A2
    results/keep.txt: x
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/results'
  - --no-figures
  - --subsets
  - '2'
  exit: 2
  expect:
  - is a directory
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: duplicated-range-column
  why: second range column silently ignored
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,range
      2,2.0531,A1,7
      2,2.0241,A1,7
      2,2.0769,A1,7
      2,2.0110,A1,7
      4,4.0140,A1,7
      4,4.0115,A1,7
      4,4.0790,A1,7
      4,4.0392,A1,7
      7,7.0209,A1,7
      7,7.0159,A1,7
      7,7.0626,A1,7
      7,7.0184,A1,7
      2,2.0118,A2,7
      2,2.0684,A2,7
      2,2.0141,A2,7
      2,2.0403,A2,7
      4,4.0498,A2,7
      4,4.0366,A2,7
      4,4.0484,A2,7
      4,4.0902,A2,7
      7,7.0345,A2,7
      7,7.0122,A2,7
      7,6.9949,A2,7
      7,7.0439,A2,7
  args: *id001
  exit: 2
  expect:
  - column 'range'
  - appears twice
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: zero-range
  why: 'kept: the precise dropout error'
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0394,A1
      2,2.0580,A1
      2,0,A1
      2,2.0356,A1
      4,4.0284,A1
      4,4.0344,A1
      4,4.0548,A1
      4,4.0386,A1
      7,7.0530,A1
      7,7.1070,A1
      7,7.0644,A1
      7,7.0027,A1
      2,2.1020,A2
      2,2.0604,A2
      2,2.0218,A2
      2,2.0772,A2
      4,4.0505,A2
      4,4.0315,A2
      4,4.0310,A2
      4,4.0202,A2
      7,7.0514,A2
      7,7.0821,A2
      7,7.0402,A2
      7,7.0626,A2
  args: *id001
  exit: 2
  expect:
  - row 4, column 'range'
  - must be > 0
  - --drop-invalid
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: zero-range-dropped
  why: a dropout log cannot be fitted without editing it
  command: calibrate
  files:
    ranges.csv: |
      true_distance,range,anchor
      2,2.0394,A1
      2,2.0580,A1
      2,0,A1
      2,2.0356,A1
      4,4.0284,A1
      4,4.0344,A1
      4,4.0548,A1
      4,4.0386,A1
      7,7.0530,A1
      7,7.1070,A1
      7,7.0644,A1
      7,7.0027,A1
      2,2.1020,A2
      2,2.0604,A2
      2,2.0218,A2
      2,2.0772,A2
      4,4.0505,A2
      4,4.0315,A2
      4,4.0310,A2
      4,4.0202,A2
      7,7.0514,A2
      7,7.0821,A2
      7,7.0402,A2
      7,7.0626,A2
  args:
  - calibrate
  - '{dir}/ranges.csv'
  - --out
  - '{dir}/out/device.yaml'
  - --no-figures
  - --subsets
  - '2'
  - --drop-invalid
  exit: 0
  expect:
  - dropped 1 of 24 ranges
  - 'A1: 1 (1 not positive)'
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: latin-1
  why: UnicodeDecodeError named no byte
  command: calibrate
  files:
    ranges.csv.b64: IyBtZXN1cukKdHJ1ZV9kaXN0YW5jZSxyYW5nZSxhbmNob3IKMiwyLjAyNTksQTEKMiwyLjAxMDMsQTEKMiwyLjA0MjUsQTEKMiwyLjA2MjYsQTEKNCw0LjA4NDEsQTEKNCw0LjA1MzMsQTEKNCw0LjAzMzQsQTEKNCw0LjAyNjUsQTEKNyw3LjA3MjUsQTEKNyw3LjA5OTAsQTEKNyw3LjA1ODIsQTEKNyw3LjAxMzAsQTEKMiwyLjAyMTMsQTIKMiwyLjA5ODAsQTIKMiwyLjA1NjEsQTIKMiwxLjk5ODAsQTIKNCw0LjA0NzUsQTIKNCw0LjAxNTEsQTIKNCw0LjAzMTEsQTIKNCw0LjAzNTQsQTIKNyw3LjAyODYsQTIKNyw3LjA2NjYsQTIKNyw3LjA0ODEsQTIKNyw3LjAzMjMsQTIK
  args: *id001
  exit: 2
  expect:
  - not UTF-8 text
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: binary
  why: unreadable message
  command: calibrate
  files:
    ranges.csv.b64: AAECAwQFBgcICQoLDA0ODxAREhMUFRYXGBkaGxwdHh8gISIjJCUmJygpKissLS4vMDEyMzQ1Njc4OTo7PD0+P0BBQkNERUZHSElKS0xNTk9QUVJTVFVWV1hZWltcXV5fYGFiY2RlZmdoaWprbG1ub3BxcnN0dXZ3eHl6e3x9fn+AgYKDhIWGh4iJiouMjY6PkJGSk5SVlpeYmZqbnJ2en6ChoqOkpaanqKmqq6ytrq+wsbKztLW2t7i5uru8vb6/wMHCw8TFxsfIycrLzM3Oz9DR0tPU1dbX2Nna29zd3t/g4eLj5OXm5+jp6uvs7e7v8PHy8/T19vf4+fr7/P3+/w==
  args: *id001
  exit: 2
  expect:
  - NUL byte
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: empty-file
  why: pandas EmptyDataError text
  command: calibrate
  files:
    ranges.csv: ''
  args: *id001
  exit: 2
  expect:
  - is empty
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: input-is-a-directory
  why: said 'no such file'
  command: calibrate
  files:
    ranges.csv/x.txt: x
  args: *id001
  exit: 2
  expect:
  - is a directory
  numeric_columns:
    ranges.csv:
      true_distance: number
      range: range
- id: nan-anchor
  why: accepted; anchor_positions ValueError traceback
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - .nan
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: &id002
  - validate
  - '{dir}/experiment.yaml'
  - --out
  - '{dir}/out'
  - --no-figures
  exit: 2
  expect:
  - anchors.A1.0
  - finite
  numeric_columns: {}
- id: inf-point
  why: the point was silently dropped
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      static:
        points:
          P1:
          - .inf
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: *id002
  exit: 2
  expect:
  - static.points.P1.0
  - finite
  numeric_columns: {}
- id: anchor-id-clash
  why: the last one won
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
        7:
        - 5.0
        - 5.0
        - 3.0
        '7':
        - 6.0
        - 5.0
        - 3.0
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: *id002
  exit: 2
  expect:
  - anchors
  - ids 7 and '7'
  numeric_columns: {}
- id: bias-realisations-2**63
  why: OverflowError traceback
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 9223372036854775808
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: *id002
  exit: 2
  expect:
  - simulation.bias_realisations
  - '10000'
  numeric_columns: {}
- id: repeats-as-text
  why: '''10'' taken as 10'
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: '10'
        bias_realisations: 2
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: *id002
  exit: 2
  expect:
  - simulation.repeats
  numeric_columns: {}
- id: run-too-large
  why: 20 million localizations attempted
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 100000
        bias_realisations: 100
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
  args: *id002
  exit: 2
  expect:
  - simulation.repeats
  - limit of 1,000,000
  numeric_columns: {}
- id: waypoint-z-1e30
  why: traceback
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      tag_height: 1.0
      dynamic:
        waypoints:
          W1:
          - 2.0
          - 2.0
          - 1.0
          W2:
            x: 18.0
            y: 2.0
            z: 1.0e+30
        route:
          speed: 1.0
          sample_interval: 1.0
          waypoint_repeats: 2
  args: *id002
  exit: 2
  expect:
  - dynamic.waypoints.W2.z
  - '1000000'
  numeric_columns: {}
- id: route-too-dense
  why: billions of route points allocated
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      tag_height: 1.0
      dynamic:
        waypoints:
          W1:
          - 2.0
          - 2.0
          - 1.0
          W2:
            x: 18.0
            y: 2.0
            z: 1.0
        route:
          speed: 1.0
          sample_interval: 1.0e-09
          waypoint_repeats: 2
  args: *id002
  exit: 2
  expect:
  - dynamic.route.sample_interval
  - limit
  numeric_columns: {}
- id: static-zero-range
  why: 'kept: the precise dropout error'
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
        measurements: static.csv
    static.csv: |
      point,anchor,range,sample
      P1,A1,5.0493,0
      P1,A2,16.2575,0
      P1,A3,17.5756,0
      P1,A4,8.2210,0
      P1,A1,0,1
      P1,A2,16.3994,1
      P1,A3,17.4799,1
      P1,A4,8.0757,1
      P1,A1,5.0277,2
      P1,A2,16.3052,2
      P1,A3,17.5578,2
      P1,A4,8.1268,2
      P2,A1,11.1788,0
      P2,A2,11.2667,0
      P2,A3,11.1726,0
      P2,A4,11.2348,0
      P2,A1,11.2025,1
      P2,A2,11.3344,1
      P2,A3,11.2227,1
      P2,A4,11.2341,1
      P2,A1,11.1340,2
      P2,A2,11.2865,2
      P2,A3,11.1562,2
      P2,A4,11.2490,2
  args: *id002
  exit: 2
  expect:
  - static.csv
  - row 6, column 'range'
  - must be > 0
  numeric_columns:
    static.csv:
      range: range
- id: static-zero-range-dropped
  why: dropouts could not be dropped on request
  command: validate
  files:
    experiment.yaml: |
      name: corpus
      anchors:
        A1:
        - 0.0
        - 0.0
        - 0.5
        A2:
        - 20.0
        - 0.0
        - 2.5
        A3:
        - 20.0
        - 10.0
        - 0.5
        A4:
        - 0.0
        - 10.0
        - 2.5
      device:
        name: flat
        accuracy: 0.0
        sigma_bin_edges:
        - 0.0
        - 100.0
        sigma:
        - 0.05
      solver: levenberg-marquardt
      simulation:
        repeats: 3
        bias_realisations: 2
      static:
        points:
          P1:
          - 4.0
          - 3.0
          - 1.2
          P2:
          - 10.0
          - 5.0
          - 1.0
        measurements: static.csv
    static.csv: |
      point,anchor,range,sample
      P1,A1,5.0493,0
      P1,A2,16.2575,0
      P1,A3,17.5756,0
      P1,A4,8.2210,0
      P1,A1,0,1
      P1,A2,16.3994,1
      P1,A3,17.4799,1
      P1,A4,8.0757,1
      P1,A1,5.0277,2
      P1,A2,16.3052,2
      P1,A3,17.5578,2
      P1,A4,8.1268,2
      P2,A1,11.1788,0
      P2,A2,11.2667,0
      P2,A3,11.1726,0
      P2,A4,11.2348,0
      P2,A1,11.2025,1
      P2,A2,11.3344,1
      P2,A3,11.2227,1
      P2,A4,11.2341,1
      P2,A1,11.1340,2
      P2,A2,11.2865,2
      P2,A3,11.1562,2
      P2,A4,11.2490,2
  args:
  - validate
  - '{dir}/experiment.yaml'
  - --out
  - '{dir}/out'
  - --no-figures
  - --drop-invalid
  exit: 0
  expect:
  - dropped 1 of 24 ranges
  - 'A1: 1 (1 not positive)'
  numeric_columns:
    static.csv:
      range: range
