# Sourced by the end-to-end scripts (PY set to a python3).
# gmsh_reads DIR FILE: Gmsh reads DIR/FILE and finds every hex's Jacobian positive.
gmsh_reads() {
  cat > "$1/check.geo" <<GEO
Merge "$2";
Plugin(AnalyseMeshQuality).JacobianDeterminant = 1;
Plugin(AnalyseMeshQuality).DimensionOfElements = 3;
Plugin(AnalyseMeshQuality).CreateView = 0;
Plugin(AnalyseMeshQuality).Run;
GEO
  local out minj
  out=$(cd "$1" && gmsh -0 -nopopup check.geo 2>&1)
  minj=$(echo "$out" | sed -n 's/.*minJ *= *\([-+0-9.eE]*\),.*/\1/p' | head -1)
  [ -n "$minj" ] || { echo "gmsh gave no Jacobian report for $2:"; echo "$out" | tail -20; exit 1; }
  "$PY" -c "import sys; sys.exit(0 if float('$minj') > 0 else 1)" \
    || { echo "gmsh: $2 has a non-positive Jacobian (minJ=$minj)"; exit 1; }
  echo "gmsh reads $2: minJ=$minj"
}
