#!/usr/bin/env bash
# The host PC of a two-machine deployment: bringup/host_pc.yaml with the LAN settings given
# (see bringup/lan_launch.sh --help and docs/deployment.md), e.g.
#   bringup/host_pc.sh --domain 42 --interface 192.168.50.1 [--peer 192.168.50.2]
exec "$(dirname "${BASH_SOURCE[0]}")/lan_launch.sh" --launch "$(dirname "${BASH_SOURCE[0]}")/host_pc.yaml" "$@"
