# The API node: `accrete serve --workers 0` (it computes nothing; the workers do). Several
# replicas are fine: every node serves the whole API over the shared database.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: accrete-api
  labels:
    app.kubernetes.io/name: accrete-api
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: accrete-api
  template:
    metadata:
      labels:
        app.kubernetes.io/name: accrete-api
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
      terminationGracePeriodSeconds: 40
      containers:
        - name: api
          image: accrete
          args: ["serve", "--workers", "0"]
          ports:
            - name: http
              containerPort: 8080
          env:
            - name: ACCRETE_BIND
              value: 0.0.0.0:8080
            - name: ACCRETE_NODE_ID
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            # The one copy of the password is the Secret's; for a managed database, put
            # its URL here instead (percent-encode special characters of the password).
            - name: POSTGRES_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: accrete
                  key: postgres-password
            - name: ACCRETE_DATABASE_URL
              value: postgres://accrete:$(POSTGRES_PASSWORD)@accrete-postgres:5432/accrete
            - name: ACCRETE_TOKEN
              valueFrom:
                secretKeyRef:
                  name: accrete
                  key: token
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 10
            failureThreshold: 3
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 10
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
---
apiVersion: v1
kind: Service
metadata:
  name: accrete-api
  labels:
    app.kubernetes.io/name: accrete-api
spec:
  selector:
    app.kubernetes.io/name: accrete-api
  ports:
    - name: http
      port: 80
      targetPort: http
