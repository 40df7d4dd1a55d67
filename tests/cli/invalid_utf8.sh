#!/usr/bin/env bash
# Bytes that are not UTF-8 in a path, key or value: exit 2 with one clear
# message showing them escaped (they once reached the JSON writer: exit 1).
set -u
ccfm=$1; expect=$(dirname "$0")/expect.sh
run() { bash "$expect" 2 "$1" "$ccfm" "${@:2}" || exit 1; }
run 'argument 3 "kap\\xFFpa=1:2:3" is not valid UTF-8' sweep --vary $'kap\xffpa=1:2:3'
run 'argument 3 "kappa=\\xFF,1" is not valid UTF-8' sweep --vary $'kappa=\xff,1'
run 'argument 2 "bad\\xFF.toml" is not valid UTF-8' simulate $'bad\xff.toml' --out /tmp/ccfm-utf8-never
run 'argument 2 "bad\\xFF.toml" is not valid UTF-8' bifurcation $'bad\xff.toml' --kappa 0.9:1:2
run 'argument 3 "vehicle.1.tau=\\xC0\\xAF" is not valid UTF-8' analyze --set $'vehicle.1.tau=\xc0\xaf'
[ ! -e /tmp/ccfm-utf8-never ] || { echo "a refused run created its --out"; exit 1; }
# Valid UTF-8 beyond ASCII still reaches the commands (here: an unknown key, named as given).
bash "$expect" 2 'kappa\xc3\xa9|kappaé: unknown key' "$ccfm" analyze --set 'kappaé=1' || exit 1
echo ok
