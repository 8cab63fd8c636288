# Sourced by tradeoff.sh and model_choices.sh: the shearlab binary (built in Release when missing), the
# base configuration and the half-size box's settings their sweeps share.
# Sets: root, S (the binary), cfg (the base JSON), half (the --set flags of the half box).
# env: BUILD_DIR (default build)
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${BUILD_DIR:-$root/build}"
if [ ! -x "$build/app/shearlab" ]; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$build" --target shearlab >/dev/null
fi
S="$build/app/shearlab"
cfg="$root/data_samples/dem/direct_shear_N1_100kPa.json"
# A preparation that times out shears regardless (its summary.json lists the warning), so that every
# variant gives a curve; the reference's does not time out.
half="--set box.length_m=0.03 --set box.width_m=0.03 --set box.depth_m=0.02 --set preparation.on_timeout=continue"
