#!/usr/bin/env bash
# Bad model files: each must exit 2 with one line naming the model file and the place (line,
# table, key), and leave no run folder behind.
set -u
FETALSIM="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect NAME PATTERN MODEL_FILE
  local name="$1" pattern="$2" model="$3" out rc
  printf '[model]\nfile = "%s"\n[run]\nduration = 0.1\n' "$model" > "$tmp/$name.scenario.toml"
  out=$("$FETALSIM" run "$tmp/$name.scenario.toml" --out "$tmp/run_$name" 2>&1 >/dev/null)
  rc=$?
  if [ "$rc" -ne 2 ]; then echo "FAIL $name: exit $rc, expected 2 ($out)"; fail=1; return; fi
  if ! grep -q -- "$pattern" <<<"$out"; then echo "FAIL $name: message '$out' lacks '$pattern'"; fail=1; return; fi
  if [ "$(wc -l <<<"$out")" -ne 1 ]; then echo "FAIL $name: message is not one line: $out"; fail=1; return; fi
  if [ -e "$tmp/run_$name" ]; then echo "FAIL $name: the rejected run left a folder"; fail=1; return; fi
  echo "ok   $name: $out"
}
seg='[[segment]]\nname = "arm"\njoint = "ball"\n'
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\ncolour = "red"\n' > "$tmp/unknown_key.toml"
printf "$seg"'parent = "torso"\nmass = 1.0\ninertia = [0.1, 0.1, 0.1]\n' > "$tmp/unknown_segment.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n'"$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n' > "$tmp/duplicate.toml"
printf "$seg"'mass = -1.0\ninertia = [0.1, 0.1, 0.1]\n' > "$tmp/negative_mass.toml"
printf "$seg"'mass = 1.0\ninertia = [1.0, 1.0, -1.0]\n' > "$tmp/inertia.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[muscle]]\nname = "m"\nf_max = 5.0\norigin = { segment = "ground", position = [0, 0, 0] }\ninsertion = { segment = "leg", position = [0, 0, 1] }\n' > "$tmp/muscle.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1,\n' > "$tmp/malformed.toml"
expect unknown_key     "unknown_key.toml:6: \[\[segment\]\] 'arm': key 'colour' is unknown" "$tmp/unknown_key.toml"
expect unknown_segment "unknown_segment.toml:4: \[\[segment\]\] 'arm': key 'parent' names segment 'torso', which does not exist" "$tmp/unknown_segment.toml"
expect duplicate       "duplicate.toml:7: \[\[segment\]\] 'arm': key 'name' = \"arm\" is used by two segments" "$tmp/duplicate.toml"
expect negative_mass   "negative_mass.toml:4: \[\[segment\]\] 'arm': key 'mass' = -1 is out of range" "$tmp/negative_mass.toml"
expect inertia         "inertia.toml:5: \[\[segment\]\] 'arm': key 'inertia' is not positive semi-definite" "$tmp/inertia.toml"
expect muscle_segment  "muscle.toml:[0-9]*: \[\[muscle\]\] 'm'.insertion: key 'segment' names segment 'leg'" "$tmp/muscle.toml"
expect malformed       "malformed.toml:[0-9]*:[0-9]*: malformed TOML" "$tmp/malformed.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = "arm"\nshape = "mesh"\nfile = "arm.stl"\n' > "$tmp/no_mesh.toml"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n' > "$tmp/arm.obj"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = "arm"\nshape = "mesh"\nfile = "arm.obj"\n' > "$tmp/bad_mesh.toml"
expect missing_mesh    "no_mesh.toml:[0-9]*: \[\[skin\]\]: key 'file' cannot be used: .*arm.stl" "$tmp/no_mesh.toml"
expect malformed_mesh  "bad_mesh.toml:[0-9]*: \[\[skin\]\]: key 'file' cannot be used: .*arm.obj:4" "$tmp/bad_mesh.toml"
printf '<mujoco>\n  <worldbody>\n    <body name="b">\n      <joint type="slide"/>\n      <geom size="0.1"/>\n    </body>\n  </worldbody>\n</mujoco>\n' > "$tmp/slide.xml"
printf '<mujoco>\n  <worldbody>\n    <body name="b">\n      <joint type="ball"/>\n      <geom size="0.1"/>\n    </body>\n  </worldbody>\n  <tendon/>\n</mujoco>\n' > "$tmp/tendon.xml"
expect mjcf_slide      "slide.xml:4: <joint>: attribute 'type': 'slide' joints are not supported" "$tmp/slide.xml"
expect mjcf_element    "tendon.xml:8: <tendon>: element <tendon> is not supported" "$tmp/tendon.xml"
printf '<mujoco>\n  <worldbody>\n    <body name="b">\n      <geom size="0.1"/>\n    </body>\n  </worldbody>\n</mujoco>\n' > "$tmp/welded.xml"
expect mjcf_no_joint   "welded.xml: the body has no degrees of freedom" "$tmp/welded.xml"
expect missing_file    "nope.toml: cannot open the model file" "$tmp/nope.toml"
# Too deep for the TOML parser (it overflowed its stack), a directory, long text quoted in full.
python3 -c "print('a.' * 50000 + 'a = 1')" > "$tmp/deep.toml"
mkdir -p "$tmp/adir.toml" "$tmp/meshdir.obj"
{ printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n'; python3 -c "print('x' * 100000 + ' = 1')"; } > "$tmp/long_key.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = "arm"\nshape = "mesh"\nfile = "meshdir.obj"\n' > "$tmp/mesh_dir.toml"
expect deep_model      "deep.toml:1: nested deeper than 64 levels" "$tmp/deep.toml"
expect model_directory "adir.toml: is a directory, not a model file" "$tmp/adir.toml"
expect long_key        "key 'x*… (100000 bytes in all)' is unknown" "$tmp/long_key.toml"
expect mesh_directory  "mesh_dir.toml:[0-9]*: \[\[skin\]\]: key 'file' '.*meshdir.obj' is not a regular file" "$tmp/mesh_dir.toml"
# Generated skins and tactile placement are bounded (10^6 triangles, 20,000 points).
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = "arm"\nshape = "cylinder"\nradius = 0.1\nlength = 1.0\naround = 100000\nalong = 100000\n' > "$tmp/huge_skin.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n[[skin]]\nsegment = "arm"\nshape = "capsule"\nradius = 1.0\nlength = 0.1\n[tactile]\nrule = [{ segment = "arm", per_cm2 = { skin = 1.0 } }]\n' > "$tmp/many_points.toml"
expect huge_skin       "huge_skin.toml:[0-9]*: \[\[skin\]\] asks for about 20000800000 triangles, more than the limit of 1000000" "$tmp/huge_skin.toml"
expect many_points     "many_points.toml:[0-9]*: \[tactile\].rule: key 'per_cm2' asks for about 13014[0-9] tactile points in all, more than the limit of 20000" "$tmp/many_points.toml"
# MJCF: tinyxml2 refuses elements nested more than 100 deep; long attribute values are cut.
python3 -c "print('<mujoco>' + '<a>' * 200 + '</a>' * 200 + '</mujoco>')" > "$tmp/deep.xml"
python3 -c "print('<mujoco><worldbody><body name=\"b\"><joint type=\"' + 's' * 100000 + '\"/><geom size=\"0.1\"/></body></worldbody></mujoco>')" > "$tmp/long.xml"
mkdir -p "$tmp/xmldir.xml"
expect mjcf_deep       "deep.xml:1: malformed XML: XML_ELEMENT_DEPTH_EXCEEDED" "$tmp/deep.xml"
expect mjcf_long       "long.xml:1: <joint>: attribute 'type': 's*… (100000 bytes in all)' joints are not supported" "$tmp/long.xml"
expect mjcf_directory  "xmldir.xml: is a directory, not a model file" "$tmp/xmldir.xml"
# Region rules and the tactile rules by total (README "Model files").
skin='[[skin]]\nsegment = "arm"\nshape = "ellipsoid"\nsemi_axes = [0.02, 0.03, 0.025]\nregion = "back"\n'
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n'"$skin"'regions = [{ name = "front", y_above = 0.5 }]\n' > "$tmp/rule_no_face.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n'"$skin"'regions = [{ name = "front", y_above = 0.0 }]\n[tactile]\nrule = [{ segment = "arm", total = 20, tpd_mm = { front = 5.0 } }]\n' > "$tmp/tpd_missing.toml"
printf "$seg"'mass = 1.0\ninertia = [0.1, 0.1, 0.1]\n'"$skin"'[tactile]\nrule = [{ total = 30000 }]\n' > "$tmp/uniform_budget.toml"
expect region_no_face  "rule_no_face.toml:[0-9]*: \[\[skin\]\].regions: matches no face" "$tmp/rule_no_face.toml"
expect tpd_missing     "tpd_missing.toml:[0-9]*: \[tactile\].rule: key 'tpd_mm' has no value for region 'back'" "$tmp/tpd_missing.toml"
expect uniform_budget  "uniform_budget.toml:[0-9]*: \[tactile\].rule: key 'total' = 30000 is out of range" "$tmp/uniform_budget.toml"
out=$("$FETALSIM" run "$tmp/long_key.scenario.toml" --out "$tmp/run_again" 2>&1 >/dev/null)
if [ "${#out}" -gt 500 ]; then echo "FAIL long_key: message of ${#out} characters"; fail=1; fi
out=$("$FETALSIM" run "$tmp/mjcf_long.scenario.toml" --out "$tmp/run_again" 2>&1 >/dev/null)
if [ "${#out}" -gt 500 ]; then echo "FAIL mjcf_long: message of ${#out} characters"; fail=1; fi
exit $fail
