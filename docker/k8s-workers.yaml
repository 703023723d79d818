# Many prism-workers as a Kubernetes Job, pointing at an existing prism-server:
#   kubectl create secret generic prism-tokens --from-literal=worker=...
#   kubectl apply -f docker/k8s-workers.yaml
# Each pod exits when the queue is empty (--exit-when-idle), so the Job completes with the sweep.
apiVersion: batch/v1
kind: Job
metadata:
  name: prism-workers
spec:
  parallelism: 16
  completions: 16
  backoffLimit: 32
  template:
    spec:
      restartPolicy: OnFailure
      terminationGracePeriodSeconds: 60
      containers:
        - name: worker
          image: prism:latest
          args: ["prism-worker", "--server", "$(PRISM_SERVER)", "--threads", "2", "--exit-when-idle",
                 "--name", "$(POD_NAME)", "--data-dir", "/data", "--models-dir", "/opt/prism/models"]
          env:
            - name: PRISM_SERVER
              value: "http://prism-server:8080"
            - name: POD_NAME
              valueFrom:
                fieldRef:
                  fieldPath: metadata.name
            - name: PRISM_WORKER_TOKEN
              valueFrom:
                secretKeyRef:
                  name: prism-tokens
                  key: worker
          resources:
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              memory: 4Gi
          volumeMounts:
            - name: data
              mountPath: /data
      volumes:
        - name: data
          emptyDir: {}
