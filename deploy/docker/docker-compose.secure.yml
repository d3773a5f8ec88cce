# DDS-Security for the compose pair (docs/security.md): each container mounts only its
# own host directory of deploy/security/make-pki.sh's output, read-only, and the entry point
# passes --security-dir to the side.
#
#   deploy/security/make-pki.sh out/pki --protection payload
#   TELEOP_PKI=$PWD/out/pki docker-compose -f deploy/docker/docker-compose.yml \
#       -f deploy/docker/docker-compose.secure.yml up
#
# TELEOP_PKI: make-pki.sh's OUT_DIR, an absolute path (its hosts/master and hosts/slave are
# mounted; the CA keys in OUT_DIR itself are not). --protection payload keeps the submessage
# headers in clear, so that the shims still record per-sample ground truth (delay_est_error_ms).
services:
  master:
    volumes:
      - ${TELEOP_PKI:?set TELEOP_PKI to make-pki.sh OUT_DIR}/hosts/master:/run/teleop/pki:ro
    environment:
      TELEOP_SECURITY_DIR: /run/teleop/pki
  slave:
    volumes:
      - ${TELEOP_PKI:?set TELEOP_PKI to make-pki.sh OUT_DIR}/hosts/slave:/run/teleop/pki:ro
    environment:
      TELEOP_SECURITY_DIR: /run/teleop/pki
  monitor:
    volumes:
      - ${TELEOP_PKI:?set TELEOP_PKI to make-pki.sh OUT_DIR}/hosts/monitor:/run/teleop/pki:ro
    environment:
      TELEOP_SECURITY_DIR: /run/teleop/pki
