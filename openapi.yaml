openapi: 3.1.0
info:
  title: tagsight
  description: 'Finds RFID-tagged objects indoors: RSSI fingerprinting fused with RGB-D detection.'
  license:
    name: MIT
    identifier: MIT
  version: 0.1.0
paths:
  /api/v1/cameras/{camera}:
    get:
      tags:
      - cameras
      operationId: cameras_get
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The camera
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Camera'
        '404':
          description: No such camera
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - cameras
      operationId: cameras_delete
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted with its frames
        '404':
          description: No such camera
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/cameras/{camera}/frames:
    post:
      tags:
      - frames
      operationId: frames_upload
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: wait
        in: query
        description: Answer with the result (200) instead of 202 at once.
        required: false
        schema:
          type:
          - boolean
          - 'null'
      - name: mode
        in: query
        description: '`fused` (default), `rgb` (whole image, no RFID) or `rfid` (no vision).'
        required: false
        schema:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/FrameMode'
      requestBody:
        description: 'multipart/form-data: `rgb` (PNG or JPEG, the camera''s size), `depth` (optional 16-bit PNG), `timestamp` (optional RFC 3339)'
        content:
          multipart/form-data:
            schema:
              type: string
        required: true
      responses:
        '200':
          description: 'With wait=true: the result'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameResult'
        '202':
          description: Queued
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameAccepted'
        '400':
          description: Malformed multipart body
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such camera
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not multipart, or an image neither PNG nor JPEG
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Wrong image size, 8-bit depth, truncated image, bad mode
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The worker queue is full; retry after the Retry-After seconds
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/cameras/{camera}/frames/{frame}:
    get:
      tags:
      - frames
      operationId: frames_get
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: frame
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The frame's result (status queued until processed)
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/FrameResult'
        '404':
          description: No such camera or frame
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/cameras/{camera}/frames/{frame}/rgb:
    get:
      tags:
      - frames
      operationId: frames_rgb
      parameters:
      - name: camera
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: frame
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The uploaded image of one of the camera's latest frames
          content:
            image/png: {}
        '404':
          description: No such frame, or no longer kept
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/devices/{device}:
    get:
      tags:
      - devices
      operationId: devices_get
      parameters:
      - name: device
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The device with its status
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DeviceView'
        '404':
          description: No such device
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - devices
      operationId: devices_delete
      parameters:
      - name: device
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted; its connection is closed
        '404':
          description: No such device
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/objects/{object}:
    get:
      tags:
      - objects
      operationId: objects_get
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectView'
        '404':
          description: No such object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - objects
      operationId: objects_delete
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted
        '404':
          description: No such object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/objects/{object}/detector:
    get:
      tags:
      - detectors
      operationId: detectors_get
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The newest detector's summary
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DetectorSummary'
        '404':
          description: No such object, or not trained yet
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/objects/{object}/detector/train:
    post:
      tags:
      - detectors
      operationId: detectors_train
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/TrainRequest'
        required: true
      responses:
        '200':
          description: Trained and stored as the newest version
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DetectorSummary'
        '404':
          description: No such object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Samples missing for a view, or invalid C
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '503':
          description: The worker queue is full
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/objects/{object}/location:
    get:
      tags:
      - objects
      operationId: objects_location
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: from_x
        in: query
        description: The asking person's position (metres, site frame); give both or neither.
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
      - name: from_y
        in: query
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
      - name: heading_deg
        in: query
        description: 'Where the person faces: 0 = +y, 90 = +x, clockwise. Defaults to 0.'
        required: false
        schema:
          type:
          - number
          - 'null'
          format: double
      responses:
        '200':
          description: The object's freshest location, with directions when from_x and from_y are given
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LocationView'
        '404':
          description: No such object, or never located
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Only one of from_x, from_y given, or not finite
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/objects/{object}/samples:
    post:
      tags:
      - detectors
      operationId: detectors_add_samples
      parameters:
      - name: object
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: 'multipart/form-data: `label` (frontal, side or negative) then one or more `image` parts (PNG or JPEG); positives are resized to the window, negatives may be whole scenes'
        content:
          multipart/form-data:
            schema:
              type: string
        required: true
      responses:
        '201':
          description: Stored; the object's sample counts
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SampleCounts'
        '400':
          description: Malformed multipart body
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such object
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Not multipart, or an image neither PNG nor JPEG
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Missing or unknown label, no image, corrupt image
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites:
    get:
      tags:
      - sites
      operationId: sites_list
      responses:
        '200':
          description: All sites
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/SiteView'
    post:
      tags:
      - sites
      operationId: sites_create
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateSite'
        required: true
      responses:
        '201':
          description: Site created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '409':
          description: Name taken
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}:
    get:
      tags:
      - sites
      operationId: sites_get
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    delete:
      tags:
      - sites
      operationId: sites_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted with everything in it
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    patch:
      tags:
      - sites
      operationId: sites_update
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/UpdateSite'
        required: true
      responses:
        '200':
          description: The updated site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/SiteView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/cameras:
    get:
      tags:
      - cameras
      operationId: cameras_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's cameras
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Camera'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - cameras
      operationId: cameras_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateCamera'
        required: true
      responses:
        '201':
          description: Camera created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Camera'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid intrinsics, rotation or size
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/captures:
    post:
      tags:
      - captures
      operationId: captures_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateCapture'
        required: true
      responses:
        '202':
          description: 'Recording: readings of the tag arriving in the window are averaged'
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CaptureView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/captures/{capture}:
    get:
      tags:
      - captures
      operationId: captures_get
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: capture
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The capture
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/CaptureView'
        '404':
          description: No such site or capture
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/devices:
    get:
      tags:
      - devices
      operationId: devices_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's devices with their status
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/DeviceView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - devices
      operationId: devices_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateDevice'
        required: true
      responses:
        '201':
          description: Device created; an enabled LLRP device is connected to at once
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/DeviceView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid kind, host, antenna or unknown reader
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/fingerprints:
    get:
      tags:
      - fingerprints
      operationId: fingerprints_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: survey
        in: query
        description: Only fingerprints of this survey.
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: The survey
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Fingerprint'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - fingerprints
      operationId: fingerprints_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/FingerprintInput'
        required: true
      responses:
        '201':
          description: Fingerprint stored
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Fingerprint'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field or unknown reader
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/fingerprints/evaluation:
    get:
      tags:
      - fingerprints
      operationId: fingerprints_evaluation
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: k
        in: query
        description: Neighbours; defaults to the site's k.
        required: false
        schema:
          type:
          - integer
          - 'null'
          minimum: 0
      - name: weighting
        in: query
        description: '`idw`, `uniform` or `paper`; defaults to the site''s.'
        required: false
        schema:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
      responses:
        '200':
          description: Leave-one-out errors
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/EvaluationView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid parameter or too few positions
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/fingerprints/import:
    post:
      tags:
      - fingerprints
      operationId: fingerprints_import
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: A JSON array of fingerprints, or CSV with header x,y,z,survey,<reader>,…
        content:
          application/json:
            schema:
              type: array
              items:
                $ref: '#/components/schemas/FingerprintInput'
          text/csv:
            schema:
              type: string
        required: true
      responses:
        '201':
          description: All rows imported
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImportSummary'
        '400':
          description: Malformed body
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '415':
          description: Neither JSON nor CSV
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: A row is invalid; nothing was imported
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/fingerprints/{fingerprint}:
    delete:
      tags:
      - fingerprints
      operationId: fingerprints_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: fingerprint
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted
        '404':
          description: No such site or fingerprint
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/locate:
    post:
      tags:
      - locate
      operationId: locate_locate
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/LocateRequest'
        required: true
      responses:
        '200':
          description: The WKNN fix
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/LocateResponse'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid RSSI, unknown reader, or location unknown
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/objects:
    get:
      tags:
      - objects
      operationId: objects_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: name
        in: query
        description: Only objects with exactly this name.
        required: false
        schema:
          type:
          - string
          - 'null'
      responses:
        '200':
          description: Objects with their locations
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/ObjectView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - objects
      operationId: objects_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateObject'
        required: true
      responses:
        '201':
          description: Object created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ObjectView'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name or tag taken in the site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/readers:
    get:
      tags:
      - readers
      operationId: readers_list
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The site's readers
          content:
            application/json:
              schema:
                type: array
                items:
                  $ref: '#/components/schemas/Reader'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
    post:
      tags:
      - readers
      operationId: readers_create
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/CreateReader'
        required: true
      responses:
        '201':
          description: Reader created
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Reader'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '409':
          description: Name taken in the site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid field
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/readers/{reader}:
    delete:
      tags:
      - readers
      operationId: readers_delete
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      - name: reader
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '204':
          description: Deleted; fingerprints keep their values but the survey ignores them
        '404':
          description: No such site or reader
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/readings:
    post:
      tags:
      - readings
      operationId: readings_post
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        content:
          application/json:
            schema:
              $ref: '#/components/schemas/ReadingsBatch'
        required: true
      responses:
        '202':
          description: Readings accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ReadingsAccepted'
        '400':
          description: Malformed JSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Too many readings
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: Invalid EPC or RSSI, unknown reader, or a timestamp more than 5 s ahead; nothing was accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/readings/impinj:
    post:
      tags:
      - readings
      operationId: impinj_post
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      requestBody:
        description: A JSON array of Impinj IoT events (webhook) or NDJSON (HTTP stream)
        content:
          application/json:
            schema:
              type: string
        required: true
      responses:
        '202':
          description: Events accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/ImpinjAccepted'
        '400':
          description: Not JSON / NDJSON
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '413':
          description: Body too large
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: An invalid EPC, an RSSI out of range or a timestamp more than 5 s ahead; nothing was accepted
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/stream:
    get:
      tags:
      - stream
      operationId: stream_stream
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '101':
          description: 'WebSocket of JSON events: location, frame, lagged'
        '400':
          description: Not a WebSocket upgrade
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /api/v1/sites/{site}/tune:
    post:
      tags:
      - sites
      operationId: sites_tune
      parameters:
      - name: site
        in: path
        required: true
        schema:
          type: integer
          format: int64
      responses:
        '200':
          description: The best settings found, applied, with the error before and after
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/TuneReport'
        '404':
          description: No such site
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
        '422':
          description: No survey to tune on
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Problem'
  /healthz:
    get:
      tags:
      - health
      operationId: health_healthz
      responses:
        '200':
          description: The server is up and its database answers
          content:
            application/json:
              schema:
                $ref: '#/components/schemas/Health'
  /metrics:
    get:
      tags:
      - health
      operationId: health_metrics
      responses:
        '200':
          description: Prometheus text exposition
          content:
            text/plain:
              schema:
                type: string
components:
  schemas:
    AppliedSettings:
      type: object
      description: The settings `tune` applied.
      required:
      - method
      - k
      - weighting
      - missing
      - default_rssi_dbm
      - change_db
      properties:
        change_db:
          type: number
          format: double
          description: The tracker's RSSI change threshold, dB.
        default_rssi_dbm:
          type: number
          format: double
        k:
          type: integer
          format: int64
        method:
          $ref: '#/components/schemas/LocateMethod'
        missing:
          $ref: '#/components/schemas/MissingMode'
        weighting:
          $ref: '#/components/schemas/Weighting'
    Camera:
      type: object
      description: A calibrated RGB-D camera of a site.
      required:
      - id
      - site_id
      - name
      - width
      - height
      - intrinsics
      - world_to_camera
      - depth_scale_m
      - created_at
      properties:
        created_at:
          type: string
          format: date-time
        depth_scale_m:
          type: number
          format: double
          description: Metres per depth unit (0.001 for Kinect millimetres).
        height:
          type: integer
          format: int32
          minimum: 0
        id:
          type: integer
          format: int64
        intrinsics:
          $ref: '#/components/schemas/CameraIntrinsics'
        name:
          type: string
        site_id:
          type: integer
          format: int64
        width:
          type: integer
          format: int32
          minimum: 0
        world_to_camera:
          $ref: '#/components/schemas/WorldToCamera'
    CameraIntrinsics:
      type: object
      description: Pinhole intrinsics in pixels with optional Brown-Conrady distortion [k1, k2, p1, p2, k3].
      required:
      - fx
      - fy
      - cx
      - cy
      properties:
        cx:
          type: number
          format: double
        cy:
          type: number
          format: double
        distortion:
          type:
          - array
          - 'null'
          items:
            type: number
            format: double
        fx:
          type: number
          format: double
        fy:
          type: number
          format: double
      additionalProperties: false
    Capture:
      type: object
      required:
      - id
      - site_id
      - epc
      - x
      - y
      - z
      - survey
      - duration_ms
      - status
      - reads
      - started_at
      properties:
        duration_ms:
          type: integer
          format: int64
        epc:
          type: string
        error:
          type:
          - string
          - 'null'
          description: Why a capture failed, in words.
        fingerprint_id:
          type:
          - integer
          - 'null'
          format: int64
        id:
          type: integer
          format: int64
        reads:
          type: integer
          format: int64
        site_id:
          type: integer
          format: int64
        started_at:
          type: string
          format: date-time
        status:
          $ref: '#/components/schemas/CaptureStatus'
        survey:
          type: string
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    CaptureStatus:
      type: string
      enum:
      - recording
      - done
      - failed
    CaptureView:
      allOf:
      - $ref: '#/components/schemas/Capture'
      - type: object
        properties:
          fingerprint:
            oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/Fingerprint'
      description: A capture with its live read count and, once done, the fingerprint it made.
    ConnectionState:
      type: string
      enum:
      - connecting
      - connected
      - error
      - disabled
    CreateCamera:
      type: object
      required:
      - name
      - width
      - height
      - intrinsics
      - world_to_camera
      properties:
        depth_scale_m:
          type:
          - number
          - 'null'
          format: double
        height:
          type: integer
          format: int32
          minimum: 0
        intrinsics:
          $ref: '#/components/schemas/CameraIntrinsics'
        name:
          type: string
        width:
          type: integer
          format: int32
          minimum: 0
        world_to_camera:
          $ref: '#/components/schemas/WorldToCamera'
      additionalProperties: false
    CreateCapture:
      type: object
      required:
      - epc
      - x
      - y
      properties:
        duration_ms:
          type:
          - integer
          - 'null'
          format: int64
        epc:
          type: string
        survey:
          type:
          - string
          - 'null'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type:
          - number
          - 'null'
          format: double
      additionalProperties: false
    CreateDevice:
      type: object
      required:
      - name
      - kind
      - antennas
      properties:
        antennas:
          type: object
          description: Antenna id as the reader numbers it -> one of the site's reader names.
          additionalProperties:
            type: string
          propertyNames:
            type: string
        enabled:
          type:
          - boolean
          - 'null'
        host:
          type:
          - string
          - 'null'
          description: The reader's address; for `impinj-iot`, the `hostname` its events carry (defaults to the name).
        kind:
          type: string
          description: '`llrp` (tagsight connects to it) or `impinj-iot` (it posts events to tagsight).'
        name:
          type: string
        port:
          type:
          - integer
          - 'null'
          format: int32
          minimum: 0
      additionalProperties: false
    CreateObject:
      type: object
      required:
      - name
      - tags
      - width_m
      - height_m
      properties:
        height_m:
          type: number
          format: double
        name:
          type: string
        tags:
          type: array
          items:
            type: string
          description: EPCs of the tags the object carries (one or more).
        width_m:
          type: number
          format: double
        window:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/WindowInput'
      additionalProperties: false
    CreateReader:
      type: object
      required:
      - name
      - x
      - y
      - z
      properties:
        name:
          type: string
          description: Unique in the site; readings and fingerprints name readers by it.
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
      additionalProperties: false
    CreateSite:
      type: object
      required:
      - name
      - width_m
      - length_m
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: The tracker's RSSI change threshold, dB; absent = the tracker's default.
        default_rssi_dbm:
          type:
          - number
          - 'null'
          format: double
          description: RSSI standing for "not heard" in `fill` mode (the paper's -90 dBm).
        delta_m:
          type:
          - number
          - 'null'
          format: double
          description: Fixed RoS half-width; null or absent = derived from the survey by leave-one-out.
        k:
          type:
          - integer
          - 'null'
          format: int64
          description: Neighbours averaged by WKNN.
        length_m:
          type: number
          format: double
        method:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/LocateMethod'
            description: |-
              `wknn` (default: weighted k nearest reference points) or `field` (the interpolated
              per-reader field, located by maximum likelihood on a fine grid).
        missing:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/MissingMode'
            description: '`penalty` (default: compare shared readers, penalise one-sided ones) or `fill`.'
        name:
          type: string
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
            description: '`idw` (default), `uniform` or `paper`.'
        width_m:
          type: number
          format: double
        window_ms:
          type:
          - integer
          - 'null'
          format: int64
      additionalProperties: false
    DetectionView:
      type: object
      required:
      - object_id
      - x
      - y
      - z
      - error_m
      - source
      - score
      - probability
      - confidence
      - bbox
      - ros1
      properties:
        bbox:
          $ref: '#/components/schemas/RectView'
        confidence:
          type: number
          format: double
          description: |-
            The probability that this fix is the object, given the detector, the RFID estimate and
            the depth check.
        error_m:
          type: number
          format: double
        object_id:
          type: integer
          format: int64
        probability:
          type: number
          format: double
          description: The detector's calibrated probability that the box holds the object.
        ros1:
          $ref: '#/components/schemas/RectView'
        ros2:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/RectView'
        score:
          type: number
          format: float
        source:
          $ref: '#/components/schemas/FixSource'
          description: '`depth` or `rgb`: a frame''s fixes are never `rfid`.'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    DetectorSummary:
      type: object
      description: A trained detector as shown, and as stored beside its model.
      required:
      - object_id
      - version
      - window
      - views
      - trained_at
      properties:
        object_id:
          type: integer
          format: int64
        trained_at:
          type: string
          format: date-time
        version:
          type: integer
          format: int64
        views:
          $ref: '#/components/schemas/Views'
        window:
          type: array
          items:
            type: integer
            minimum: 0
    DeviceStatus:
      type: object
      required:
      - status
      - reads_total
      - reads_per_s
      - unknown_epc_reads
      properties:
        last_error:
          type:
          - string
          - 'null'
        last_report_at:
          type:
          - string
          - 'null'
          format: date-time
        reads_per_s:
          type: number
          format: double
        reads_total:
          type: integer
          format: int64
          minimum: 0
        status:
          $ref: '#/components/schemas/ConnectionState'
        unknown_epc_reads:
          type: integer
          format: int64
          description: |-
            Reads of EPCs that no object of the site carries: a tag registered with a typo, or one
            not registered yet, shows up here.
          minimum: 0
    DeviceView:
      allOf:
      - $ref: '#/components/schemas/DeviceStatus'
      - type: object
        required:
        - id
        - site_id
        - name
        - kind
        - port
        - antennas
        - enabled
        - created_at
        properties:
          antennas:
            type: object
            additionalProperties:
              type: string
            propertyNames:
              type: string
          created_at:
            type: string
            format: date-time
          enabled:
            type: boolean
          host:
            type:
            - string
            - 'null'
          id:
            type: integer
            format: int64
          kind:
            type: string
          name:
            type: string
          port:
            type: integer
            format: int32
            minimum: 0
          site_id:
            type: integer
            format: int64
    EvaluationView:
      type: object
      description: |-
        Leave-one-out over positions: each position is located with every fingerprint taken there
        held out.
      required:
      - rmse_m
      - mean_m
      - p50_m
      - p90_m
      - max_m
      - unlocated
      - points
      properties:
        max_m:
          type: number
          format: double
        mean_m:
          type: number
          format: double
        p50_m:
          type: number
          format: double
        p90_m:
          type: number
          format: double
        points:
          type: array
          items:
            $ref: '#/components/schemas/PointErrorView'
        rmse_m:
          type: number
          format: double
        unlocated:
          type: integer
          description: Points that could not be located once held out (too few shared readers).
          minimum: 0
    Fingerprint:
      type: object
      description: One reference point of a survey.
      required:
      - id
      - site_id
      - x
      - y
      - z
      - survey
      - rssi
      - created_at
      properties:
        created_at:
          type: string
          format: date-time
        id:
          type: integer
          format: int64
        rssi:
          type: object
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        samples:
          type:
          - integer
          - 'null'
          format: int64
        site_id:
          type: integer
          format: int64
        survey:
          type: string
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    FingerprintInput:
      type: object
      required:
      - x
      - y
      - rssi
      properties:
        rssi:
          type: object
          description: Mean RSSI in dBm per reader name; null or absent = not heard.
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        rssi_std:
          type:
          - object
          - 'null'
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        samples:
          type:
          - integer
          - 'null'
          format: int64
        survey:
          type:
          - string
          - 'null'
          description: Several surveys of one site (e.g. one per tag orientation) are matched together.
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type:
          - number
          - 'null'
          format: double
      additionalProperties: false
    FixSource:
      type: string
      enum:
      - rfid
      - depth
      - rgb
    FrameAccepted:
      type: object
      required:
      - frame_id
      properties:
        frame_id:
          type: integer
          format: int64
    FrameMode:
      type: string
      enum:
      - fused
      - rgb
      - rfid
    FrameResult:
      type: object
      description: A frame's result as answered and as stored.
      required:
      - frame_id
      - camera_id
      - status
      - mode
      - captured_at
      - timings_ms
      - detections
      properties:
        camera_id:
          type: integer
          format: int64
        captured_at:
          type: string
          format: date-time
        detections:
          type: array
          items:
            $ref: '#/components/schemas/DetectionView'
        error:
          type:
          - string
          - 'null'
        frame_id:
          type: integer
          format: int64
        mode:
          $ref: '#/components/schemas/FrameMode'
        status:
          $ref: '#/components/schemas/FrameStatus'
        timings_ms:
          $ref: '#/components/schemas/TimingsMs'
    FrameStatus:
      type: string
      enum:
      - queued
      - done
      - failed
    Health:
      type: object
      required:
      - status
      properties:
        status:
          type: string
    ImpinjAccepted:
      type: object
      required:
      - accepted
      - unknown
      - ignored
      properties:
        accepted:
          type: integer
          minimum: 0
        ignored:
          type: integer
          description: Events that are not tag reads, or lack a field a tag read needs.
          minimum: 0
        unknown:
          type: integer
          description: Tag events whose hostname or antenna maps to no reader of the site (see its devices).
          minimum: 0
    ImportSummary:
      type: object
      required:
      - imported
      properties:
        imported:
          type: integer
          minimum: 0
    LocateMethod:
      type: string
      enum:
      - wknn
      - field
    LocateRequest:
      type: object
      required:
      - rssi
      properties:
        k:
          type:
          - integer
          - 'null'
          minimum: 0
        rssi:
          type: object
          description: Mean RSSI in dBm per reader name; null or absent = not heard.
          additionalProperties:
            type:
            - number
            - 'null'
            format: double
          propertyNames:
            type: string
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
      additionalProperties: false
    LocateResponse:
      type: object
      required:
      - x
      - y
      - z
      - error_m
      - neighbors
      properties:
        error_m:
          type: number
          format: double
          description: Weighted spatial spread of the neighbours, metres.
        neighbors:
          type: array
          items:
            $ref: '#/components/schemas/NeighborView'
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    LocationView:
      type: object
      required:
      - x
      - y
      - z
      - error_m
      - source
      - state
      - since
      - confidence
      - timestamp
      - age_s
      properties:
        age_s:
          type: number
          format: double
          description: Seconds since then, on the site's clock (the readings' own timestamps).
        bearing_deg:
          type:
          - number
          - 'null'
          format: double
        camera_id:
          type:
          - integer
          - 'null'
          format: int64
        clock:
          type:
          - integer
          - 'null'
          format: int32
          minimum: 0
        confidence:
          type: number
          format: double
          description: The probability that the object is within a metre of (x, y).
        distance_m:
          type:
          - number
          - 'null'
          format: double
        error_m:
          type: number
          format: double
          description: Radius that holds the object with probability 0.68.
        frame_id:
          type:
          - integer
          - 'null'
          format: int64
        phrase:
          type:
          - string
          - 'null'
        since:
          type: string
          format: date-time
          description: 'When the object''s current state began: for a still object, when it last stopped.'
        source:
          $ref: '#/components/schemas/FixSource'
        state:
          $ref: '#/components/schemas/MotionState'
        timestamp:
          type: string
          format: date-time
          description: When the newest evidence behind the answer was taken.
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    MissingMode:
      type: string
      enum:
      - penalty
      - fill
    MotionState:
      type: string
      enum:
      - unknown
      - stationary
      - moving
    NeighborView:
      type: object
      required:
      - fingerprint_id
      - x
      - y
      - distance
      - weight
      properties:
        distance:
          type: number
          format: double
        fingerprint_id:
          type: integer
          format: int64
        weight:
          type: number
          format: double
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    ObjectView:
      allOf:
      - type: object
      - type: object
        properties:
          location:
            oneOf:
            - type: 'null'
            - $ref: '#/components/schemas/LocationView'
    PointErrorView:
      type: object
      required:
      - id
      - x
      - y
      - est_x
      - est_y
      - error_m
      properties:
        error_m:
          type: number
          format: double
        est_x:
          type: number
          format: double
        est_y:
          type: number
          format: double
        id:
          type: integer
          format: int64
        x:
          type: number
          format: double
        y:
          type: number
          format: double
    Problem:
      type: object
      description: RFC 9457 problem details.
      required:
      - type
      - title
      - status
      - detail
      properties:
        detail:
          type: string
        status:
          type: integer
          format: int32
          minimum: 0
        title:
          type: string
        type:
          type: string
    Reader:
      type: object
      description: A fixed antenna at world position (x, y, z) metres.
      required:
      - id
      - site_id
      - name
      - x
      - y
      - z
      properties:
        id:
          type: integer
          format: int64
        name:
          type: string
        site_id:
          type: integer
          format: int64
        x:
          type: number
          format: double
        y:
          type: number
          format: double
        z:
          type: number
          format: double
    ReadingInput:
      type: object
      required:
      - epc
      - reader
      - rssi_dbm
      properties:
        channel_index:
          type:
          - integer
          - 'null'
          format: int32
          description: The RF channel the reader hopped to (0-based), where it reports one.
          minimum: 0
        doppler_hz:
          type:
          - number
          - 'null'
          format: double
          description: 'The reader''s Doppler estimate, Hz: a moving tag shifts it, which ends stillness.'
        epc:
          type: string
        phase_rad:
          type:
          - number
          - 'null'
          format: double
          description: The backscatter phase, radians in [0, 2π), where the reader reports it.
        reader:
          type: string
          description: Reader name.
        rssi_dbm:
          type: number
          format: double
        timestamp:
          type:
          - string
          - 'null'
          format: date-time
          description: When the reader saw the tag (RFC 3339); defaults to arrival. Windows use this clock.
      additionalProperties: false
    ReadingsAccepted:
      type: object
      required:
      - accepted
      - unknown_epc
      - dropped
      properties:
        accepted:
          type: integer
          description: Readings of the site's objects' tags that entered the windows.
          minimum: 0
        dropped:
          type: integer
          description: 'Readings not used: late for a moving track''s window.'
          minimum: 0
        unknown_epc:
          type: integer
          description: Readings of tags that belong to no object (recorded only by survey captures).
          minimum: 0
    ReadingsBatch:
      type: object
      required:
      - readings
      properties:
        readings:
          type: array
          items:
            $ref: '#/components/schemas/ReadingInput'
      additionalProperties: false
    RectView:
      type: object
      required:
      - x
      - y
      - w
      - h
      properties:
        h:
          type: integer
          format: int32
        w:
          type: integer
          format: int32
        x:
          type: integer
          format: int32
        y:
          type: integer
          format: int32
    SampleCounts:
      type: object
      description: Sample counts of an object per label.
      required:
      - frontal
      - side
      - negative
      properties:
        frontal:
          type: integer
          format: int64
        negative:
          type: integer
          format: int64
        side:
          type: integer
          format: int64
    ScoreView:
      type: object
      description: One setting's score on the site's surveys.
      required:
      - mean_m
      - p50_m
      - located
      - total
      properties:
        located:
          type: integer
          minimum: 0
        mean_m:
          type: number
          format: double
          description: Mean error, an unlocated point counting as half the survey's extent, m.
        p50_m:
          type: number
          format: double
          description: Median error of the located points, m.
        total:
          type: integer
          minimum: 0
    Site:
      type: object
      description: A surveyed floor. `delta_m` is the fixed RoS half-width, or null when derived from the survey.
      required:
      - id
      - name
      - width_m
      - length_m
      - default_rssi_dbm
      - k
      - weighting
      - missing
      - window_ms
      - method
      - fill_from_survey
      - created_at
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: The tracker's RSSI change threshold, dB; null = the tracker's default.
        created_at:
          type: string
          format: date-time
        default_rssi_dbm:
          type: number
          format: double
        delta_m:
          type:
          - number
          - 'null'
          format: double
        fill_from_survey:
          type: boolean
          description: |-
            Whether `default_rssi_dbm` follows the survey (set from it after each import) or was
            set by a client.
        id:
          type: integer
          format: int64
        k:
          type: integer
          format: int64
        length_m:
          type: number
          format: double
        method:
          $ref: '#/components/schemas/LocateMethod'
          description: 'How live RSSI is matched: `wknn` or `field`.'
        missing:
          $ref: '#/components/schemas/MissingMode'
          description: How readers heard on one side only are compared.
        name:
          type: string
        weighting:
          $ref: '#/components/schemas/Weighting'
          description: How the k nearest reference points are averaged.
        width_m:
          type: number
          format: double
        window_ms:
          type: integer
          format: int64
    SiteView:
      allOf:
      - $ref: '#/components/schemas/Site'
      - type: object
        required:
        - effective_delta_m
        properties:
          derived_delta_m:
            type:
            - number
            - 'null'
            format: double
            description: |-
              Leave-one-out p90 error of the survey, clamped to between the survey's grid cell and half
              the floor's diagonal; null until the survey has two positions.
          effective_delta_m:
            type: number
            format: double
            description: '`delta_m` if fixed, else the derived value, else the paper''s 1.04 m.'
      description: A site with the RoS half-width in force.
    TimingsMs:
      type: object
      required:
      - decode
      - rfid
      - depth
      - hog
      - total
      properties:
        decode:
          type: number
          format: double
        depth:
          type: number
          format: double
        hog:
          type: number
          format: double
        rfid:
          type: number
          format: double
        total:
          type: number
          format: double
    TrainRequest:
      type: object
      properties:
        c:
          type:
          - number
          - 'null'
          format: double
          description: SVM cost; absent = chosen by 5-fold cross-validation.
      additionalProperties: false
    TuneReport:
      type: object
      description: What `POST /sites/{site}/tune` answers.
      required:
      - applied
      - before
      - after
      - validation
      - candidates
      properties:
        after:
          $ref: '#/components/schemas/ScoreView'
        applied:
          $ref: '#/components/schemas/AppliedSettings'
        before:
          $ref: '#/components/schemas/ScoreView'
          description: The site's settings before, scored the same way.
        candidates:
          type: integer
          description: How many settings were scored.
          minimum: 0
        validation:
          type: string
          description: |-
            `cross_survey` (two or more surveys: train on one, test on the others) or
            `leave_one_out`.
    UpdateSite:
      type: object
      properties:
        change_db:
          type:
          - number
          - 'null'
          format: double
          description: A number fixes the tracker's change threshold; `null` returns to the default.
        default_rssi_dbm:
          type:
          - number
          - 'null'
          format: double
        delta_m:
          type:
          - number
          - 'null'
          format: double
          description: A number fixes delta; `null` returns to the derived value.
        k:
          type:
          - integer
          - 'null'
          format: int64
        length_m:
          type:
          - number
          - 'null'
          format: double
        method:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/LocateMethod'
        missing:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/MissingMode'
        name:
          type:
          - string
          - 'null'
        weighting:
          oneOf:
          - type: 'null'
          - $ref: '#/components/schemas/Weighting'
        width_m:
          type:
          - number
          - 'null'
          format: double
        window_ms:
          type:
          - integer
          - 'null'
          format: int64
      additionalProperties: false
    ViewSummary:
      type: object
      description: How one view's SVM (frontal or side) was trained.
      required:
      - positives
      - negatives
      - hard_negatives
      - c
      - train_accuracy
      properties:
        c:
          type: number
          format: double
        cv_accuracy:
          type:
          - number
          - 'null'
          format: double
        hard_negatives:
          type: integer
          minimum: 0
        negatives:
          type: integer
          minimum: 0
        positives:
          type: integer
          minimum: 0
        train_accuracy:
          type: number
          format: double
    Views:
      type: object
      description: The training summaries of a detector's two views.
      required:
      - frontal
      - side
      properties:
        frontal:
          $ref: '#/components/schemas/ViewSummary'
        side:
          $ref: '#/components/schemas/ViewSummary'
    Weighting:
      type: string
      enum:
      - idw
      - uniform
      - paper
    WindowInput:
      type: object
      required:
      - width
      - height
      properties:
        height:
          type: integer
          format: int32
          minimum: 0
        width:
          type: integer
          format: int32
          minimum: 0
      additionalProperties: false
    WorldToCamera:
      type: object
      description: X_cam = R X_world + t (OpenCV's solvePnP convention); `rotation` is row-major.
      required:
      - rotation
      - translation
      properties:
        rotation:
          type: array
          items:
            type: array
            items:
              type: number
              format: double
        translation:
          type: array
          items:
            type: number
            format: double
      additionalProperties: false
tags:
- name: sites
  description: Floors and their localisation settings
- name: readers
  description: 'Antennas: the dimensions of a fingerprint'
- name: fingerprints
  description: The surveyed RSSI map
- name: locate
  description: One-off WKNN fixes
- name: captures
  description: Surveying a point from live readings
- name: readings
  description: Live RSSI readings
- name: objects
  description: Tagged objects and where they are
- name: cameras
  description: Calibrated RGB-D cameras
- name: frames
  description: RGB-D frames through the fused pipeline
- name: detectors
  description: HOG-SVM detector training
- name: devices
  description: 'Real readers: LLRP and Impinj IoT'
- name: stream
  description: Live events
- name: health
  description: Liveness and metrics
