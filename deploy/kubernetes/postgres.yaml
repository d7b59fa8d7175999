# A single-pod PostgreSQL to try the manifests out (not highly available, no backups):
# for real use, set ACCRETE_DATABASE_URL in api.yaml and worker.yaml to a managed database or an operator's
# cluster and drop this file from kustomization.yaml.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: accrete-postgres
  labels:
    app.kubernetes.io/name: accrete-postgres
spec:
  serviceName: accrete-postgres
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: accrete-postgres
  template:
    metadata:
      labels:
        app.kubernetes.io/name: accrete-postgres
    spec:
      containers:
        - name: postgres
          image: postgres:16
          ports:
            - name: postgres
              containerPort: 5432
          env:
            - name: POSTGRES_USER
              value: accrete
            - name: POSTGRES_DB
              value: accrete
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: accrete
                  key: postgres-password
            - name: PGDATA
              value: /var/lib/postgresql/data/pgdata
          readinessProbe:
            exec:
              command: ["pg_isready", "-U", "accrete", "-d", "accrete"]
            periodSeconds: 5
          resources:
            requests:
              cpu: 250m
              memory: 512Mi
          volumeMounts:
            - name: data
              mountPath: /var/lib/postgresql/data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
---
apiVersion: v1
kind: Service
metadata:
  name: accrete-postgres
  labels:
    app.kubernetes.io/name: accrete-postgres
spec:
  selector:
    app.kubernetes.io/name: accrete-postgres
  ports:
    - name: postgres
      port: 5432
      targetPort: postgres
