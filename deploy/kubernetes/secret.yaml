# The API token and the database URL. Replace the values (or create the Secret yourself:
#   kubectl create secret generic accrete --from-literal=token=... --from-literal=database-url=...
# and drop this file from kustomization.yaml).
apiVersion: v1
kind: Secret
metadata:
  name: accrete
type: Opaque
stringData:
  token: change-me
  database-url: postgres://accrete:change-me@accrete-postgres:5432/accrete
  postgres-password: change-me
