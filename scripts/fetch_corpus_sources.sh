#!/usr/bin/env bash
# Extracts one source image folder of the real corpus (issue 20; docs/network.md,
# "Real corpus") from a git copy of its public repository into DEST, ready to be
# listed in build_training_corpus.sh's SOURCES. Only these sources exist:
#   lewis    OpenDroneMap/odm_data_lewis           images/*           train, CC0-1.0
#   zr10     b3kL0g2010/ZR10_Image-Injection_data  101SIYI_IMG_GEO/*  train, MIT
#   isfm     vinstray/i-sfm                        DJI_*.JPG (root)   val only
#   keiosfc  OpenDroneMap-ja/odm_data_keioSFC      img/*              val only
# GIT is a git directory (bare or a clone's .git) of that repository, or an
# empty/absent path: then `git clone --bare https://github.com/OWNER/NAME GIT`.
# Files missing from a partial copy (e.g. ≥ 4 MiB blobs) are skipped and counted.
#
# zr10: the repository's 101SIYI_IMG_GEO/ copies carry positions assigned by
# image index (log start + 3 s × index), not by capture time. This script
# geotags them again by time with exiftool: the capture time is the camera's
# own DateTimeOriginal (UTC; whole seconds), read from the untouched originals
# 101SIYI_IMG/ of the same name and written back; the track is the repository's
# PX4 log extract gps_utc.csv (8 fixes/s, UTC) converted to GPX; `exiftool -geotag`
# interpolates by time at camera time + 2 s (--geosync, exiftool's -geosync): the
# camera clock runs 2 s behind the log's GPS time, measured on the block's COLMAP
# reference (docs/network.md, "Real corpus": the similarity fit of the reference
# centres to the log positions leaves 7.9 m RMS at 0 s, 2.3 m at +2 s).
# Images whose camera clock was not set (year < 2000: IMG_0001, IMG_0002 read
# 1970) are left out. Finally every image is checked for EXIF GPS.
# Exit status: 0 done, 1 failure, 2 bad arguments.
set -euo pipefail
source "$(dirname "$0")/lib/workflow.sh"

USAGE="usage: scripts/fetch_corpus_sources.sh [--geosync S] NAME GIT DEST

NAME: lewis | zr10 | isfm | keiosfc. GIT: git directory of its repository
(cloned bare from GitHub if absent). DEST: folder the images are written to.
  --geosync S   zr10 only: seconds added to the camera clock before geotagging
                (exiftool -geosync; default 2, the measured clock offset)"

geosync=2
while [ $# -gt 0 ]; do
  case $1 in
    -h|--help) echo "$USAGE"; exit 0 ;;
    --geosync) [ $# -ge 2 ] || usage_error "--geosync needs a value"; geosync=$2; shift 2 ;;
    -*) usage_error "unknown option $1" ;;
    *) break ;;
  esac
done
[ $# -eq 3 ] || usage_error "NAME, GIT and DEST are required"
name=$1 git_dir=$2 dest=$3
[[ $geosync =~ ^[+-]?[0-9]+(\.[0-9]+)?$ ]] || usage_error "--geosync expects seconds, got '$geosync'"

case $name in
  lewis) repo=OpenDroneMap/odm_data_lewis; select='^images/[^/]+\.(jpe?g|JPE?G)$' ;;
  zr10) repo=b3kL0g2010/ZR10_Image-Injection_data; select='^101SIYI_IMG_GEO/[^/]+\.(jpe?g|JPE?G)$' ;;
  isfm) repo=vinstray/i-sfm; select='^DJI_[^/]+\.JPG$' ;;
  keiosfc) repo=OpenDroneMap-ja/odm_data_keioSFC; select='^img/[^/]+\.(jpe?g|JPE?G)$' ;;
  *) usage_error "unknown source '$name' (lewis, zr10, isfm, keiosfc)" ;;
esac
command -v git > /dev/null 2>&1 || die "git not found"
command -v exiftool > /dev/null 2>&1 || die "exiftool not found (scripts/install_deps.sh installs it)"

if ! git --git-dir="$git_dir" rev-parse --verify -q HEAD > /dev/null 2>&1; then
  [ ! -e "$git_dir" ] || [ -z "$(ls -A "$git_dir")" ] || die "$git_dir is not a git directory"
  echo "cloning https://github.com/$repo into $git_dir"
  git clone -q --bare "https://github.com/$repo" "$git_dir" || die "git clone of $repo failed"
fi
g() { git --git-dir="$git_dir" "$@"; }

mkdir -p "$dest"
# extract PATH OUT: the blob at HEAD:PATH into OUT; 1 if the copy lacks it.
extract() { g cat-file blob "HEAD:$1" > "$2.tmp" 2> /dev/null && mv "$2.tmp" "$2" || { rm -f "$2.tmp"; return 1; }; }
written=0 missing=0
while IFS= read -r path; do
  if extract "$path" "$dest/${path##*/}"; then written=$((written + 1)); else missing=$((missing + 1)); fi
done < <(g ls-tree -r --name-only HEAD | grep -E "$select")
echo "$name: $written images from $repo into $dest ($missing listed but missing from this copy)"
[ "$written" -gt 0 ] || die "no images extracted"

if [ "$name" = zr10 ]; then
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  extract gps_utc.csv "$work/gps_utc.csv" || die "gps_utc.csv (the flight log's GPS) missing from $git_dir"
  # gps_utc.csv: timestamp,utc_usec,lat,lon,alt_msl,utc  ->  GPX 1.1 track (UTC).
  awk -F, 'NR == 1 { print "<?xml version=\"1.0\" encoding=\"UTF-8\"?>";
                     print "<gpx version=\"1.1\" creator=\"fetch_corpus_sources.sh\"><trk><trkseg>"; next }
           { s = int($2 / 1e6); us = $2 - s * 1e6;
             printf "<trkpt lat=\"%s\" lon=\"%s\"><ele>%s</ele><time>%s.%06dZ</time></trkpt>\n",
                    $3, $4, $5, strftime("%Y-%m-%dT%H:%M:%S", s, 1), us }
           END { print "</trkseg></trk></gpx>" }' "$work/gps_utc.csv" > "$work/track.gpx"
  echo "zr10: flight log $(($(wc -l < "$work/gps_utc.csv") - 1)) fixes," \
    "$(sed -n 3p "$work/track.gpx" | grep -o '<time>[^<]*') .. $(tail -n 2 "$work/track.gpx" | head -1 | grep -o '<time>[^<]*')"
  kept=0 dropped=""
  for img in "$dest"/*; do
    base=${img##*/}
    extract "101SIYI_IMG/$base" "$work/orig.jpg" || die "original 101SIYI_IMG/$base missing"
    camera_time=$(exiftool -q -q -s3 -DateTimeOriginal "$work/orig.jpg")
    if [[ ! $camera_time =~ ^(2[0-9]{3}):[0-9]{2}:[0-9]{2}\ [0-9:]{8}$ ]]; then
      dropped="$dropped $base($camera_time)"; rm -f "$img"; continue
    fi
    exiftool -q -overwrite_original -gps:all= "-DateTimeOriginal=$camera_time" "-CreateDate=$camera_time" "$img"
    kept=$((kept + 1))
  done
  [ -z "$dropped" ] || echo "zr10: left out (camera clock not set):$dropped"
  exiftool -q -q -overwrite_original -geotag "$work/track.gpx" '-geotime<${DateTimeOriginal}+00:00' \
    -geosync="$geosync" -ext jpg "$dest" || true
  without=$(exiftool -q -q -m -T -GPSLatitude -ext jpg "$dest" | grep -c '^-$' || true)
  echo "zr10: $kept images geotagged from the flight log by camera time (geosync $geosync s); $without without GPS"
  [ "$without" -eq 0 ] || die "$without zr10 images got no position (outside the log?)"
fi
