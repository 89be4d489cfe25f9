# Configuration of openapi-python-client for openapi.json:
#   openapi-python-client generate --path openapi/openapi.json --config openapi/openapi-python-client.yaml
# The generator reads JSON, text/* and application/octet-stream bodies only; the plots are
# image/svg+xml, which is XML text, so their functions return the SVG document as a string.
project_name_override: mmplan-client
package_name_override: mmplan_client
content_type_overrides:
  image/svg+xml: text/plain
