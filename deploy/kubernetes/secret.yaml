# The API token and the database password (the API and worker pods build the database URL
# from it, so it is kept once). Replace the values (or create the Secret yourself:
#   kubectl create secret generic accrete --from-literal=token=... --from-literal=postgres-password=...
# and drop this file from kustomization.yaml).
apiVersion: v1
kind: Secret
metadata:
  name: accrete
type: Opaque
stringData:
  token: change-me
  postgres-password: change-me
