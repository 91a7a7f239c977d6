# Example: MAVLink 2 signing. Make a key with
#   python -c "import secrets; print(secrets.token_hex(32))" > ~/.bcpilot/signing.key
# Unsigned or wrongly signed commands, overrides, mission and parameter writes
# are then rejected and counted (unsigned HEARTBEAT is still accepted).
signing_key_file: ~/.bcpilot/signing.key
