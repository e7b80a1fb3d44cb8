# The shapes of the quality tables (quality_table.sh, fig15_table.sh), one `row NAME ARGS...`
# call each: the reference surfaces of tests/data/surfaces, analytic shapes (uniform and
# adaptive), the gmsh-doc CAD part and the volpack MRI scan where those files exist. The caller
# sets here= (the source tree) and tool= (the vdbmesh binary), sources this file, defines
# row() and calls quality_rows.
surfaces="$here/tests/data/surfaces"
test_data="$(dirname "$(dirname "$tool")")/test_data" # what the tests unpack into the build tree
cad="${CAD_STL:-$test_data/component8.stl}"
mri=/usr/share/doc/libvolpack1-dev/examples/brainsmall.den
# Without the package installed, the tests' copy.
[ -f "$mri" ] || mri="$(find "$test_data" -name brainsmall.den 2>/dev/null | head -1)"
quality_rows() {
    for s in bone bunny kitten; do
        [ -f "$surfaces/$s.obj" ] && row "$s" -read "$surfaces/$s.obj" dim=48 -hex
    done
    row sphere -sphere voxel=0.05 -hex level=0
    row torus -torus voxel=0.05 -hex level=0
    row bubble -bubble voxel=0.05 -hex level=0
    row box -box voxel=0.05 -hex level=0
    # Adaptive meshes (template transitions): a region of interest on the sphere (its feature error
    # stays under eps=0.4 once every boundary vertex reaches the surface, so it refines nowhere), and
    # the torus's feature error at eps=0.2.
    row sphere-roi -sphere voxel=0.012 -hex err=roi roi=sphere:0.7,0,0,0.5
    row torus-feature -torus voxel=0.012 -hex err=feature eps=0.2
    [ -f "$cad" ] && row cad-component8 -read "$cad" dim=64 -hex
    [ -f "$mri" ] && row mri-level1 -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex level=1
    # The scan at the level the topology test picks (level 0: level 1 would change it), as a user
    # running `-hex -smooth` gets it.
    [ -f "$mri" ] && row mri-auto -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex
    # The scan adaptive: level 2 refined where its feature error exceeds 0.3 voxel.
    [ -f "$mri" ] && row mri-adaptive -read "$mri" dims=128,128,84 offset=62 type=uint8 iso=60 -hex level=2 err=feature eps=0.3
}
