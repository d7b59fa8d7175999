# kubectl apply -k deploy/kubernetes      (after editing secret.yaml and the image below)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: accrete
resources:
  - secret.yaml
  - postgres.yaml   # a single-pod PostgreSQL to try things out; drop it for a managed database
  - api.yaml
  - worker.yaml
images:
  - name: accrete
    newName: accrete            # your registry's name for the image built from ../../Dockerfile
    newTag: "0.1.0"
