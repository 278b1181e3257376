#!/usr/bin/env python3
"""Generates docs/cgp-functions.md from resources/cgp-functions.tsv (run from the repo root:
python3 resources/cgp-functions-md.py). The TSV is the reference; test_cgp_runtime checks that
it agrees with cgprt::functions() row by row and that the Markdown lists every function."""
import csv
import pathlib

root = pathlib.Path(__file__).resolve().parent.parent
rows = list(csv.DictReader(open(root / "resources" / "cgp-functions.tsv", newline=""),
                           delimiter="\t"))

out = []
out.append("# CGP-IP function set\n")
out.append("Generated from `resources/cgp-functions.tsv` by `resources/cgp-functions-md.py`; "
           "do not edit by hand.\n")
out.append("""The functions of Table I of paper 000 (CGP-IP hand detection) plus `const` and the
input-selection functions `INP`, `INPP`, `SKIP`, in the order of `cgprt::functions()` (the
genome's function gene indexes this order; genome JSON stores the names).
Implementation: `core/cgp/runtime/cgpruntime.{h,cpp}` (OpenCV only; copied into every export).

Conventions:

- Every function works on single-channel `CV_32F` images of one size (a's size; b is the same
  size, otherwise a is used for b) and returns an image of that size and type.
- Every result is sanitised: NaN becomes 0, values are clamped to [-1e6, 1e6]; an OpenCV
  exception inside a function gives an all-zero image. No function throws.
- Genes (Table II): p0 real (kept finite, used as a constant), p1 and p2 integers in [-16, 16],
  gf (Gabor frequency) in [0, 16], go (Gabor orientation) in [-8, 8]. Out-of-range genes are
  clamped. Radii use |p1| and |p2|.
- "normalised to 8 bits" means min-max normalisation to [0, 255] (`cv::normalize`,
  `NORM_MINMAX`, `CV_8U`); a constant image becomes 0.
- Detectors that need 8-bit images work on a copy area-downsampled (`INTER_AREA`, integer
  factor) to at most 160 columns (canny, goodFeaturesToTrack), 80 columns
  (findCircles, sIFTa, opticFlow) or 32 columns (grabCut), which bounds their cost.
- Deterministic: no randomness except grabCut's k-means, which runs from a fixed RNG state.
- `reads` lists what a function depends on (a, b = connection 0, 1; p0, p1, p2, gf, go = genes;
  inp = the input pointer). Genes a function does not read do not change its output.
- Input selection (evaluator): the 7 inputs are grey, R, G, B, H, S, V (`cgprt::splitInputs`);
  the pointer starts at 0 for every image; `cgprt::selectInput` implements the rules below.
- Exported code calls the same kernels through `cgprt::fn::<name>(a[, b], params)`, e.g.
  `cv::Mat node7 = cgprt::fn::gauss(node3, {.p1 = 7, .p2 = -7});`; `const` is
  `cgprt::fn::constant(size, params)`.
""")
out.append("""`cost` is the time of one call on a 320x240 image in microseconds, one core, as
`bench_cgp_functions` measured it when the table was last updated (a guide to what a genome
costs; the benchmark prints the current figures).
""")
out.append("| # | name | arity | reads | OpenCV | meaning | cost (us) |")
out.append("|---|------|-------|-------|--------|---------|-----------|")
for i, r in enumerate(rows):
    meaning = r["meaning"].replace("|", "\\|")
    out.append(f"| {i} | `{r['name']}` | {r['arity']} | {r['reads']} | `{r['opencv']}` | {meaning} | {r['cost_us']} |")
out.append("")
(root / "docs" / "cgp-functions.md").write_text("\n".join(out) + "\n")
print(f"wrote docs/cgp-functions.md ({len(rows)} functions)")
