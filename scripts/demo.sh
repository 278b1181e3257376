#!/usr/bin/env bash
# THE MAIN JOB: install, build, create the demo project, evolve a fingertip filter, export it,
# draw it, apply it, and take a screenshot of every page. Everything lands in build/demo/.
#   DEMO_EVALUATIONS=N   evolution budget (default 40000; the run stops earlier at training MCC 0.85)
#   DEMO_TARGET=F        target fitness 1 - |MCC| (default 0.15)    DEMO_SEED=N  demo scene seed (default 1)
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

bash scripts/setup.sh
bash scripts/build.sh

hy="$root/build/bin/handeye"
out="$root/build/demo"
project="$out/demo.handeye"
seed=${DEMO_SEED:-1}
evaluations=${DEMO_EVALUATIONS:-40000}
target=${DEMO_TARGET:-0.15}
export QT_QPA_PLATFORM=${QT_QPA_PLATFORM:-offscreen}

mkdir -p "$out"
rm -f "$project" "$project-wal" "$project-shm"
echo "== demo project"
"$hy" demo create "$project" --seed "$seed"
"$hy" project info "$project"

echo "== plugins"
"$hy" plugins

have_evolution=0
"$hy" plugins --json | grep -q '"id":"evolution"' && have_evolution=1

if ((have_evolution)); then
  echo "== evolve run (class icub-fingertips, $evaluations evaluations)"
  run_json=$("$hy" evolve run "$project" --class icub-fingertips \
    --max-evaluations "$evaluations" --target-fitness "$target" --json | tail -n 1)
  run=$(sed -n 's/.*"run":\([0-9][0-9]*\).*/\1/p' <<<"$run_json")
  [[ -n "$run" ]] || { echo "demo: could not read the run id from: $run_json" >&2; exit 1; }
  "$hy" evolve status "$project" "$run"
  echo "== evolve export"
  rm -rf "$out/filter"
  "$hy" evolve export "$project" "$run" --out "$out/filter"
  echo "== evolve graph"
  if command -v dot >/dev/null; then
    "$hy" evolve graph "$project" "$run" --out "$out/graph.svg" --image icub_01
  fi
  "$hy" evolve graph "$project" "$run" --out "$out/graph.dot"
  echo "== evolve apply"
  "$hy" evolve apply "$project" "$run" icub_01 icub_12 --out "$out/applied"
  # The island model over Open MPI (when built with it and mpirun is there): a small run,
  # threaded and over 2 ranks, on a copy of the project; both must end with the same genome.
  mpi_project="$out/mpi.handeye"
  rm -f "$mpi_project" "$mpi_project-wal" "$mpi_project-shm"
  mpi_check=$("$hy" evolve run "$project" --mpi 2>&1 || true)  # without mpirun: says if MPI is built in
  if command -v mpirun >/dev/null && grep -q "needs an MPI launcher" <<<"$mpi_check"; then
    echo "== evolve run --mpi (a small run threaded and over 2 MPI ranks: the same genome)"
    [[ $(id -u) -eq 0 ]] && export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
    "$hy" project backup "$project" "$mpi_project" --force >/dev/null
    small=(--class icub-fingertips --islands 4 --sync-interval 10 --nodes 30 --max-evaluations 800
      --working-size 160x120 --seed 5 --threads 1 --json)
    threaded=$("$hy" evolve run "$mpi_project" "${small[@]}" 2>/dev/null | tail -n 1)
    spread=$(mpirun --oversubscribe -np 2 "$hy" evolve run "$mpi_project" "${small[@]}" --mpi 2>/dev/null |
      tail -n 1)
    genome() { sed -n 's/.*"genome":\({.*}\),"genomeArtefact".*/\1/p' <<<"$1"; }
    [[ -n "$(genome "$threaded")" && "$(genome "$threaded")" == "$(genome "$spread")" ]] ||
      { echo "demo: the run over 2 MPI ranks differs from the threaded run" >&2; exit 1; }
    "$hy" evolve status "$mpi_project"
    echo "same best genome threaded and over 2 ranks"
  else
    echo "== evolve run --mpi: skipped (this build has no MPI support or mpirun is missing)"
  fi
else
  echo "== the evolution plugin is not loaded: skipping evolve run / export / graph / apply"
fi

have_localization=0
"$hy" plugins --json | grep -q '"id":"localization"' && have_localization=1
if ((have_localization)); then
  # The demo project holds the simulator's table dataset (section 5.1 of paper 002).
  # --hidden auto: the paper picked its hidden layer by the errors of various sizes (Fig. 7);
  # auto picks it by the error on held-out training rows, never the test rows (README).
  echo "== locate train: the paper's ANN (one 13-H-1 network per axis, H chosen on held-out training rows, 10 runs)"
  "$hy" locate train "$project" --model ann --hidden auto
  echo "== locate train: ann3 (one 3-output network, Adam; 1 run)"
  "$hy" locate train "$project" --model ann3 --runs 1
  echo "== locate train: GP symbolic regression"
  "$hy" locate train "$project" --model gp
  echo "== locate evaluate: the localization table (Table 2, per-axis mm, Table 3)"
  "$hy" locate evaluate "$project" --scatter "$out/localization-scatter.png"
  echo "== locate export"
  rm -rf "$out/localization"
  for m in ann ann3 gp; do "$hy" locate export "$project" "$m" --out "$out/localization"; done
else
  echo "== the localization plugin is not loaded: skipping locate train / evaluate / export"
fi

have_mesh=0
"$hy" plugins --json | grep -q '"id":"mesh"' && have_mesh=1
if ((have_mesh)); then
  # The demo project holds one simulated two-view approach per test object (banana-demo ...).
  echo "== mesh fuse (paper heuristic and qhull convex hull, every demo recording)"
  fuse_json=$("$hy" mesh fuse "$project" --json | tail -n 1)
  mesh=$(grep -o '"id":[0-9]*' <<<"$fuse_json" | head -n 1 | cut -d: -f2)
  [[ -n "$mesh" ]] || { echo "demo: could not read a mesh id from: $fuse_json" >&2; exit 1; }
  "$hy" mesh list "$project"
  echo "== mesh evaluate (e_mean per object, mask IoU, Table I)"
  "$hy" mesh evaluate "$project" --plot "$out/mesh-fig8.png"
  echo "== mesh render (VTK offscreen; starts its own Xvfb when there is no display)"
  "$hy" mesh render "$project" "$mesh" --out "$out/mesh.png" --no-cameras
  "$hy" mesh render "$project" "$mesh" --out "$out/mesh-cameras.png"
  echo "== mesh export and grasp replay"
  "$hy" mesh export "$project" "$mesh" --format ply --out "$out/mesh.ply"
  "$hy" mesh export "$project" "$mesh" --format csv --out "$out/mesh-diameters.csv"
  "$hy" mesh grasp "$project" "$mesh" --out "$out/mesh-grasp.csv" | tail -n 4
else
  echo "== the mesh plugin is not loaded: skipping mesh fuse / evaluate / render"
fi

echo "== screenshots"
shots=()
for page in $("$hy" screenshot --list-pages); do
  "$hy" screenshot --project "$project" --page "$page" --out "$out/screenshot-$page.png" --settle-ms 1500
  shots+=("$out/screenshot-$page.png")
done

echo
echo "== results in $out"
echo "  project       $project   (open it: $hy $project)"
if ((have_evolution)); then
  echo "  run           $run  ($hy evolve status $project $run)"
  echo "  filter        $out/filter/   (standalone C++: filter.cpp, CMakeLists.txt, genome.json)"
  [[ -f "$out/graph.svg" ]] && echo "  graph         $out/graph.svg"
  echo "  graph (dot)   $out/graph.dot"
  echo "  applied       $out/applied/   (masks and overlays of icub_01, icub_12)"
  [[ -f "$mpi_project" ]] && echo "  MPI runs      $mpi_project   (the same small run threaded and over 2 ranks)"
fi
if ((have_localization)); then
  echo "  localization  $out/localization/   (ann.onnx, ann.h, ann.json, ann3.*, gp.h, gp.txt)"
  echo "  Fig. 8        $out/localization-scatter.png"
fi
if ((have_mesh)); then
  echo "  mesh          $out/mesh.png, mesh-cameras.png (mesh $mesh rendered), mesh-fig8.png (Fig. 8 box plots)"
  echo "  mesh files    $out/mesh.ply, mesh-diameters.csv, mesh-grasp.csv"
fi
for s in "${shots[@]}"; do echo "  screenshot    $s"; done
