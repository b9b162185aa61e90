#!/usr/bin/env bash
# The mosaic PC of a two-machine deployment: bringup/mosaic_pc.yaml with the LAN settings given
# (see bringup/lan_launch.sh --help and docs/deployment.md), e.g.
#   bringup/mosaic_pc.sh --domain 42 --interface 192.168.50.2 [--peer 192.168.50.1]
exec "$(dirname "${BASH_SOURCE[0]}")/lan_launch.sh" --launch "$(dirname "${BASH_SOURCE[0]}")/mosaic_pc.yaml" "$@"
