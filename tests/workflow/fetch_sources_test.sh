#!/usr/bin/env bash
# scripts/fetch_corpus_sources.sh on a miniature of the zr10 repository made
# here from the bundled sample (no outside data): 101SIYI_IMG/ originals with
# camera times (one with the unset 1970 clock), 101SIYI_IMG_GEO/ copies with
# wrong positions, a gps_utc.csv flight log. The copies must get the log's
# positions interpolated at the camera time + 2 s (the default --geosync, the
# measured clock offset), the 1970 frame must be left out, --geosync 0 must use
# the camera time as it is; bad arguments exit 2.
source "$(dirname "$0")/test_lib.sh"
script=$SOURCE_DIR/scripts/fetch_corpus_sources.sh
work=$WORK_DIR/fetch_sources
rm -rf "$work"
mkdir -p "$work/repo/101SIYI_IMG" "$work/repo/101SIYI_IMG_GEO"
log=$work/out.log
images=("$SAMPLE_IMAGES"/IMG_0000[1-3].JPG)
times=("2026:01:13 03:04:24" "2026:01:13 03:04:27" "1970:01:01 00:03:45")
for i in 0 1 2; do
  name=IMG_000$((i + 1)).jpg
  cp "${images[$i]}" "$work/repo/101SIYI_IMG/$name"
  exiftool -q -overwrite_original -gps:all= "-DateTimeOriginal=${times[$i]}" "$work/repo/101SIYI_IMG/$name"
  cp "${images[$i]}" "$work/repo/101SIYI_IMG_GEO/$name"
  exiftool -q -overwrite_original -GPSLatitude=1 -GPSLatitudeRef=N -GPSLongitude=1 -GPSLongitudeRef=E \
    "-DateTimeOriginal=2026:01:13 03:00:00" "$work/repo/101SIYI_IMG_GEO/$name"
done
# Log: 03:04:20 -> 03:04:30 UTC, latitude 10.000 -> 10.010, altitude 100 -> 110 m.
t0=$(date -u -d '2026-01-13 03:04:20' +%s)
{
  echo "timestamp,utc_usec,lat,lon,alt_msl,utc"
  for k in 0 1 2 3 4 5 6 7 8 9 10; do
    echo "$k,$(((t0 + k) * 1000000)),$(awk -v k=$k 'BEGIN { printf "%.4f", 10 + 0.001 * k }'),20.0,$((100 + k)),x"
  done
} > "$work/repo/gps_utc.csv"
git -C "$work/repo" init -q
git -C "$work/repo" add -A
git -C "$work/repo" -c user.name=test -c user.email=test@example.com commit -q -m sample

expect_exit 0 "$log" "$script" zr10 "$work/repo/.git" "$work/out"
check "the two frames with a camera time are kept" test "$(ls "$work/out" | wc -l)" -eq 2
check "the frame whose clock reads 1970 is named and left out" contains "$log" "IMG_0003.jpg(1970"
lat_alt() { exiftool -q -n -s3 -GPSLatitude -GPSAltitude "$1" | tr '\n' ' '; }
read -r lat alt <<< "$(lat_alt "$work/out/IMG_0001.jpg")"
check "position interpolated at the camera time + 2 s (03:04:26: 10.006, $lat)" \
  awk -v a="$lat" 'BEGIN { exit !(a > 10.00599 && a < 10.00601) }'
check "altitude from the log (106 m, $alt)" awk -v a="$alt" 'BEGIN { exit !(a > 105.99 && a < 106.01) }'
check "the camera time is written back" \
  test "$(exiftool -q -s3 -DateTimeOriginal "$work/out/IMG_0002.jpg")" = "2026:01:13 03:04:27"

expect_exit 0 "$log" "$script" --geosync 0 zr10 "$work/repo/.git" "$work/out_sync"
read -r lat alt <<< "$(lat_alt "$work/out_sync/IMG_0002.jpg")"
check "--geosync 0: the camera time as it is (03:04:27: 10.007, $lat)" \
  awk -v a="$lat" 'BEGIN { exit !(a > 10.00699 && a < 10.00701) }'

expect_exit 2 "$log" "$script" no_such_source "$work/repo/.git" "$work/x"
check "an unknown source is named" contains "$log" "unknown source 'no_such_source'"
expect_exit 2 "$log" "$script" zr10
expect_exit 2 "$log" "$script" --geosync soon zr10 "$work/repo/.git" "$work/x"
mkdir -p "$work/not_git" && touch "$work/not_git/file"
expect_exit 1 "$log" "$script" zr10 "$work/not_git" "$work/x"
check "a folder that is not a git directory is named" contains "$log" "is not a git directory"
finish
