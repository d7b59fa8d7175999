# The workers: one `accrete work` process per pod (no HTTP listener); scale with
#   kubectl scale deployment/accrete-worker --replicas=8
# A pod that is evicted or scaled down gets SIGTERM: its running run gives its claim back
# at once and another pod takes it. If the container dies instead, its restart in the same
# pod (same name, so same node id) re-queues the run at start; a pod that is gone for good
# leaves it to the rescuer after the lease (60 s).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: accrete-worker
  labels:
    app.kubernetes.io/name: accrete-worker
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: accrete-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: accrete-worker
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      terminationGracePeriodSeconds: 60
      containers:
        - name: worker
          image: accrete
          args: ["work"]
          env:
            - name: ACCRETE_NODE_ID
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: ACCRETE_WORKERS
              value: "1"
            - name: ACCRETE_SCRATCH_DIR
              value: /tmp
            # One rayon thread per requested core (rounded up to whole cores).
            - name: ACCRETE_THREADS_PER_RUN
              valueFrom:
                resourceFieldRef:
                  containerName: worker
                  resource: requests.cpu
                  divisor: "1"
            # The one copy of the password is the Secret's; for a managed database, put
            # its URL here instead (percent-encode special characters of the password).
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: accrete
                  key: postgres-password
            - name: ACCRETE_DATABASE_URL
              value: postgres://accrete:$(POSTGRES_PASSWORD)@accrete-postgres:5432/accrete
          # No HTTP probes: `accrete work` listens on nothing. It exits (and is restarted)
          # when the database cannot be reached at start; later database trouble is
          # retried, and the runs it held are protected by their leases.
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 4Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          # The root file system is read-only: figures are drawn in this emptyDir (the
          # worker refuses to start when it cannot write its scratch directory).
          volumeMounts:
            - name: scratch
              mountPath: /tmp
      volumes:
        - name: scratch
          emptyDir:
            sizeLimit: 1Gi
