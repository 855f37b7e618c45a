image: café.png
